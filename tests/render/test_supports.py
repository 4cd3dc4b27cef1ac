"""A replay of a run with a hand on a support shows the support: the renderer's scene and the
replayed robot are those the run used (model/supports.py), not the bare robot file."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pandas as pd
from helpers import ROOT

from hwbc_cli.experiment.scenario import load_scenario
from hwbc_cli.render.replay import Run, robot_of, scene_spec_of
from hwbc_cli.render.video import scene_model


def _run(scenario: Path) -> Run:
    s = load_scenario(scenario)
    info = {"scenario": s.to_dict(), "robot": s.robot, "variant": "int_over_com"}
    return Run(Path("/nonexistent/run"), info, pd.DataFrame(), "ok", "")


def test_the_support_is_in_the_rendered_scene_where_the_plant_had_it():
    run = _run(ROOT / "scenarios" / "multi_contact" / "hand_on_table.yaml")
    robot = robot_of(run)
    assert "hand_r" in robot.contacts.names and "hand_r" not in robot.hands
    model = scene_model(robot, 64, 64, scene_spec_of(run))
    box = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "hand_r_support")
    plant_box = mujoco.mj_name2id(robot.mj_model, mujoco.mjtObj.mjOBJ_GEOM, "hand_r_support")
    assert box >= 0 and plant_box >= 0
    np.testing.assert_array_equal(model.geom_pos[box], robot.mj_model.geom_pos[plant_box])
    np.testing.assert_array_equal(model.geom_size[box], robot.mj_model.geom_size[plant_box])


def test_a_run_without_supports_renders_the_robot_file():
    run = _run(ROOT / "scenarios" / "com_step.yaml")
    model = scene_model(robot_of(run), 64, 64, scene_spec_of(run))
    assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "hand_r_support") == -1
    assert model.ngeom == robot_of(run).mj_model.ngeom
