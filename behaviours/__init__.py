"""navmem's behaviour plugins (installed as ``navmem_behaviours``).

One passive module per lower-level behaviour of the paper: the fifteen of its
section 3 (cross corridor; turn right, turn left and go away in a curve; the
three-way crossing's six entry/exit behaviours and its go-away; the four-way
crossing's left, right, straight and go-away), and a sixteenth that goes beyond the paper:
turn back in a dead end (turn_back; the paper's maze has no dead ends, and the bundled map
maze has ten). Each is a handful of constants
(NAME, REGION_KINDS, INPUTS, ENTRY, EXIT, ENDS; see section 7 of navmem.py);
the coordinator discovers them by scanning this package, checks them with
navmem.check_behaviour and registers them. ``navmem behaviours`` lists them.
"""
