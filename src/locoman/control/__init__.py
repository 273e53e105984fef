"""Controllers: what runs on the robot's computer.  They see measurements, never the plant."""
