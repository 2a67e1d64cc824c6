"""Cross the corridor: go along it and out at the far end, seeing the walls and feeling them."""

NAME = "cross_corridor"
REGION_KINDS = ("corridor",)
INPUTS = ("class_of_view", "class_of_contact")        # "at sight"
ENTRY = "any"
EXIT = "straight"
ENDS = "region_left"
