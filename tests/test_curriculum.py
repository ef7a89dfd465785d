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
    none = Curriculum(CurriculumConfig(), "none")
    assert none.stage == 3 and none.s.level == 0.0
    pd = Curriculum(CurriculumConfig(pd_decay_iterations=4), "pd")
    pd.update(stats())
    assert pd.stage == 2
    for _ in range(4):
        pd.update(stats())
    assert pd.stage == 3 and pd.s.level == 0.0
