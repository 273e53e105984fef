"""The paper's applications beyond one operator guiding one robot (section 1)."""
