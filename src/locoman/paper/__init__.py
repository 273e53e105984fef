"""The paper's analytic model in its own coordinates, and the errata it was checked against."""
