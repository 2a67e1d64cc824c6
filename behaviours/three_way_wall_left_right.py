"""Three-way crossing entered with its wall on the left: turn right."""

NAME = "three_way_wall_left_right"
REGION_KINDS = ("three_way",)
INPUTS = ("class_of_view", "class_of_contact", "class_of_turned_angle")  # at sight, with memory
ENTRY = "wall_left"
EXIT = "right"
ENDS = "region_left"
