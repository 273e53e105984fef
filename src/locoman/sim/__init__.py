"""The simulated world: plants, the operator, sensor faults, recorders and the loop."""
