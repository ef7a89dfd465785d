"""Stage logic of the assistive force curriculum from synthetic statistics."""

from spotter.assist.curriculum import Curriculum, CurriculumConfig, IterationStats

CFG = CurriculumConfig(
    stage1_min_iterations=3,
    stage1_max_iterations=10,
    entry_survival=0.8,
    entry_tracking=0.4,
    ramp_iterations=4,
    stage2_max_iterations=20,
    threshold=0.1,
    stage3_survival=0.6,
    stage3_tracking=0.3,
    stage1_penalty=0.5,
    penalty_max=4.0,
    level_floor=0.1,
    handover_max=0.8,
)


def stats(assist=(0.3, 0.3), survival=0.9, unassisted=None, tracking=0.5, unassisted_tracking=0.5):
    return IterationStats(
        assist=assist,
        assisted_survival=survival,
        unassisted_survival=unassisted,
        tracking=tracking,
        unassisted_tracking=unassisted_tracking,
    )


def test_stage1_waits_for_minimum_then_enters_stage2_by_criterion():
    c = Curriculum(CFG)
    assert c.stage == 1 and c.s.penalty == 0.5 and c.s.level == 1.0
    c.update(stats())
    c.update(stats())
    assert c.stage == 1  # under the minimum
    events = c.update(stats())
    assert c.stage == 2 and c.s.switches == [{"stage": 2, "iteration": 3, "forced": False}]
    assert events and "stage 2" in events[0]


def test_stage1_poor_survival_waits_until_the_cap():
    c = Curriculum(CFG)
    for _ in range(9):
        c.update(stats(survival=0.2))
    assert c.stage == 1
    c.update(stats(survival=0.2))
    assert c.stage == 2 and c.s.switches[-1]["forced"]


def test_stage2_schedule_penalty_level_handover():
    c = Curriculum(CFG)
    for _ in range(3):
        c.update(stats())
    c.update(stats(unassisted=0.0))  # 1 of 4 ramp iterations
    assert abs(c.s.penalty - (0.5 + 0.25 * 3.5)) < 1e-9
    assert abs(c.s.level - (1.0 - 0.25 * 0.9)) < 1e-9
    assert abs(c.s.unassisted_share - 0.25 * 0.8) < 1e-9
    for _ in range(5):
        c.update(stats(unassisted=0.0))
    assert abs(c.s.level - 0.1) < 1e-9 and abs(c.s.penalty - 4.0) < 1e-9


def in_stage2(**changes) -> Curriculum:
    """A curriculum with CFG's settings changed by `changes`, just past its (criterion) entry into Stage 2."""
    from dataclasses import replace

    c = Curriculum(replace(CFG, **changes))
    for _ in range(3):
        c.update(stats())
    assert c.stage == 2
    return c


def test_an_unassisted_share_from_the_start_grows_from_there():
    c = in_stage2(unassisted_start=0.4)
    assert c.s.unassisted_share == 0.4  # unchanged from the start until the ramp begins
    c.update(stats(unassisted=0.0))  # 1 of 4 ramp iterations: a quarter of the way from 0.4 to 0.8
    assert abs(c.s.unassisted_share - (0.4 + 0.25 * 0.4)) < 1e-9


def test_the_timed_release_shortens_the_held_part_of_each_episode_over_the_ramp():
    c = in_stage2(hold_floor=0.2)
    assert c.s.hold_share == 1.0
    c.update(stats(unassisted=0.0))  # 1 of 4 ramp iterations
    assert abs(c.s.hold_share - (1.0 - 0.25 * 0.8)) < 1e-9
    for _ in range(5):
        c.update(stats(unassisted=0.0))
    assert abs(c.s.hold_share - 0.2) < 1e-9
    for _ in range(20):
        c.update(stats(unassisted=0.0))
    assert c.stage == 3 and c.s.hold_share == 0.0
    assert Curriculum(CFG).s.hold_share == 1.0 and CFG.hold_floor == 1.0  # the default holds whole episodes


def test_stage3_needs_each_force_low_and_unassisted_survival():
    c = Curriculum(CFG)
    for _ in range(3):
        c.update(stats())
    c.update(stats(assist=(0.05, 0.15), unassisted=0.9))  # right force above 10 %
    assert c.stage == 2
    c.update(stats(assist=(0.05, 0.05), unassisted=0.3))  # forces low, but the unassisted fall
    assert c.stage == 2
    c.update(stats(assist=(0.05, 0.05), unassisted=0.9, unassisted_tracking=0.1))  # they survive standing still
    assert c.stage == 2
    c.update(stats(assist=(0.05, 0.09), unassisted=0.7))
    assert c.stage == 3 and not c.s.switches[-1]["forced"]
    assert c.s.level == 0.0 and c.s.unassisted_share == 1.0 and c.s.penalty == 0.0
    c.update(stats(assist=(0.5, 0.5)))  # stage 3 is final
    assert c.stage == 3


def test_stage3_forced_after_stage2_cap():
    c = Curriculum(CFG)
    for _ in range(3):
        c.update(stats())
    for _ in range(20):
        c.update(stats(assist=(0.3, 0.3), unassisted=0.1))
    assert c.stage == 3 and c.s.switches[-1] == {"stage": 3, "iteration": 23, "forced": True}


def test_threshold_is_configurable():
    c = Curriculum(CurriculumConfig(**{**CFG.__dict__, "threshold": 0.2}))
    for _ in range(3):
        c.update(stats())
    c.update(stats(assist=(0.15, 0.15), unassisted=0.9))
    assert c.stage == 3


def test_state_dict_round_trip_keeps_stage():
    c = Curriculum(CFG)
    for _ in range(5):
        c.update(stats(unassisted=0.0))
    d = c.state_dict()
    c2 = Curriculum(CFG)
    c2.load_state_dict(d)
    assert c2.stage == 2 and c2.s.iteration == 5 and c2.s.level == c.s.level and c2.s.switches == c.s.switches


def test_none_and_pd_modes():
    none = Curriculum(CurriculumConfig(mode="none"))
    assert none.stage == 3 and none.s.level == 0.0
    pd = Curriculum(CurriculumConfig(mode="pd", pd_decay_iterations=4))
    pd.update(stats())
    assert pd.stage == 2
    for _ in range(4):
        pd.update(stats())
    assert pd.stage == 3 and pd.s.level == 0.0


def test_the_adaptive_decay_follows_the_held_robots_survival():
    """adaptive_survival 0.8: full rate with no falls, standstill at the target, backing off below it."""
    pd = Curriculum(
        CurriculumConfig(mode="pd", pd_decay_iterations=10, adaptive_survival=0.8, stage2_max_iterations=50)
    )
    pd.update(stats(survival=1.0))  # enters Stage 2 with the level at 1
    pd.update(stats(survival=1.0))
    assert pd.stage == 2 and abs(pd.s.level - 0.9) < 1e-9
    pd.update(stats(survival=0.8))
    assert abs(pd.s.level - 0.9) < 1e-9  # at the target: no progress
    pd.update(stats(survival=0.7))
    assert abs(pd.s.level - 0.95) < 1e-9  # half the margin below the target: back by half a step
    pd.update(stats(survival=0.0))
    assert pd.s.level == 1.0  # never above full help
    for _ in range(10):
        pd.update(stats(survival=1.0))
    assert pd.stage == 3 and pd.s.switches[-1] == {"stage": 3, "iteration": 15, "forced": False}
    stuck = Curriculum(
        CurriculumConfig(mode="pd", pd_decay_iterations=10, adaptive_survival=0.8, stage2_max_iterations=5)
    )
    for _ in range(6):
        stuck.update(stats(survival=0.5))
    assert stuck.stage == 3 and stuck.s.switches[-1]["forced"] and stuck.s.level == 0.0


def test_the_adaptive_ramp_drives_the_learned_schedule_and_survives_a_resume():
    cfg = CurriculumConfig(**{**CFG.__dict__, "adaptive_survival": 0.8})
    c = Curriculum(cfg)
    for _ in range(3):
        c.update(stats(survival=0.9))  # Stage 2 at the third iteration
    c.update(stats(survival=0.9, unassisted=0.0))  # half the full rate: 1/8 of the ramp
    assert c.stage == 2 and abs(c.s.progress - 0.125) < 1e-9
    assert abs(c.s.penalty - (0.5 + 0.125 * 3.5)) < 1e-9 and abs(c.s.unassisted_share - 0.125 * 0.8) < 1e-9
    resumed = Curriculum(cfg)
    resumed.load_state_dict(c.state_dict())
    resumed.update(stats(survival=1.0, unassisted=0.0))
    assert abs(resumed.s.progress - 0.375) < 1e-9
