"""Three-way crossing entered with its wall on the right: turn left."""

NAME = "three_way_wall_right_left"
REGION_KINDS = ("three_way",)
INPUTS = ("class_of_view", "class_of_contact", "class_of_turned_angle")  # at sight, with memory
ENTRY = "wall_right"
EXIT = "left"
ENDS = "region_left"
