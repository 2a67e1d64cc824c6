"""Trained models that come with navmem (installed as ``navmem_models``).

``paper-robot.npz``: the robot ``navmem demo`` shows on the paper's map. Every behaviour's
Q-table after 10,000 decisions of learning (the best of ten, each tried on 20 validation
scenarios), written by navmem.save_robot; its image module is not stored but trained again on
loading (navmem.load_robot, a few seconds). A robot that no longer fits the code (other cameras,
actions, physics or behaviours) is refused with the reason, and the demo then trains one
quickly; the tests check that this one fits. Make it again, after such a change, with

    navmem demo --train --iterations 10000 --keep-best 20 --save-robot models/paper-robot.npz
"""
