"""An episode depends on its seed alone, not on the episodes the simulator ran before it."""

import numpy as np

from learners.algorithms.random_driver import RandomPolicy
from sim import GoalSeekingPolicy, Simulator, load_preset


def test_an_episode_does_not_depend_on_the_one_before():
    scenario = load_preset("fence")
    warm = Simulator(scenario)
    ended_in_contact = 0
    for seed in range(12):
        # goal-seeking drives into the fence and often ends pressed against it: the case where solver state
        # left in the physics engine (contacts, penetration bias) would leak into the next episode
        before = warm.run_episode(GoalSeekingPolicy(), np.random.default_rng(seed), record=True)
        ended_in_contact += bool(before.trajectory.contact[-1])
        rng_seed = 1000 + seed
        fresh = Simulator(scenario).run_episode(
            RandomPolicy(np.random.default_rng(rng_seed)), np.random.default_rng(rng_seed), record=True
        )
        again = warm.run_episode(
            RandomPolicy(np.random.default_rng(rng_seed)), np.random.default_rng(rng_seed), record=True
        )
        assert fresh.summary() == again.summary()
        np.testing.assert_array_equal(fresh.trajectory.true_pose, again.trajectory.true_pose)
    assert ended_in_contact >= 2  # the test exercised what it is about


def test_placing_the_robot_leaves_no_solver_state_behind():
    from sim.physics import World
    from sim.platform import COMPACT, PIONEER_3DX

    for platform in (COMPACT, PIONEER_3DX):
        scenario = load_preset("no-obstacles")
        used = World(scenario, platform)
        used.place(1.0, 1.0, np.pi)  # facing the left wall, 1 m away
        for _ in range(40):  # drive into the wall and keep pushing: contact and penetration correction
            used.advance(0.5, 0.0, 0.1, clearance=0.0)
        assert used.contact_bearing() is not None
        fresh = World(scenario, platform)
        for world in (used, fresh):
            world.place(2.5, 2.5, 0.3)
            for _ in range(5):
                world.advance(0.4, 0.5, 0.1, clearance=0.0)
        assert used.pose() == fresh.pose()
