"""What a run leaves behind: metrics, CSV, figures, meshcat scenes and reports."""
