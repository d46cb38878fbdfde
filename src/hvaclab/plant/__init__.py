"""The virtual plant: a house cooled by a variable-speed split air conditioner."""
