"""Trained models that come with navmem (installed as ``navmem_models``).

``paper-robot.npz``: the robot ``navmem demo`` shows on the paper's map, every behaviour's
Q-table after 10,000 decisions of learning (navmem.save_robot; the image module is trained
again on loading, navmem.load_robot). Make it again, after a change that makes it stale, with

    navmem demo --train --iterations 10000 --save-robot models/paper-robot.npz
"""
