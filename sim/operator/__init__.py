"""A simulated human operator for the pick-and-place, one documented model per module.

perception (what the head camera shows) → frames (mental rotation) → movement
(submovements) → workspace (the pen's volume) → touch (forces felt) → strategy
(the briefed task) → participant (people differ, practice helps) → human (the
`sim.teleop.Operator` that ties them together) → trial (one judged trial).
"""
