"""The five paper scenarios on a frictionless plant (no joint damping, no joint friction): every
variant stands. With Table II's hand damping and the exact projectors alone Int-over-CoM and HRO
fell in hand_trajectory (a sole lifted at 8.5 s and 10.0 s): the arms' weak directions, which the
exact projectors strip of the posture damping, resonated with the 0.6 Hz hand motion. The
interaction task's arm damping floor (ControllerParams.arm_damping_floor, issue 37; before it the
regularized posture damping projector, posture_damping_reg = 0.01) keeps them standing. Long (15
runs, two processes): marked slow."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest

from hwbc_cli.experiment.scenario import load_scenarios
from hwbc_cli.model.robot import robots_dir
from hwbc_cli.plant.params import PlantParams
from hwbc_cli.run.base import run_batch

pytestmark = pytest.mark.slow

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"


def test_every_paper_scenario_stands_without_joint_damping_or_friction(tmp_path):
    plant = PlantParams()  # every option off: the plant is the controller's model
    assert plant.joint_damping == 0.0 and plant.joint_friction == 0.0
    paper = [s for s in load_scenarios([SCENARIOS], robots_dir()) if s.paper.startswith("Fig.")]
    scenarios = [replace(s, plant=plant) for s in paper]
    assert len(scenarios) == 5
    records = run_batch([(s, v) for s in scenarios for v in s.variants], tmp_path, executor=2)
    assert len(records) == sum(len(s.variants) for s in scenarios)
    failed = [f"{r.scenario}/{r.variant}: {r.status} {r.reason}".strip() for r in records if r.status != "ok"]
    assert not failed, "frictionless runs that did not end ok:\n" + "\n".join(failed)
