"""Four-way crossing: go straight across."""

NAME = "four_way_straight"
REGION_KINDS = ("four_way",)
INPUTS = ("class_of_view", "class_of_contact", "class_of_turned_angle")  # at sight, with memory
ENTRY = "any"
EXIT = "straight"
ENDS = "region_left"
