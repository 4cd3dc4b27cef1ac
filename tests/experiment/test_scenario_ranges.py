"""Every number of a scenario has a physical range (issue 13), and a file's problems are all reported.

The scenario below holds every number the schema reads, each on its own line marked `# @field.path`;
a test puts one value into one marked line and expects the loader's message to name the file, that
line, the field and the allowed range as written here (not as the loader computes it).
"""

from __future__ import annotations

from pathlib import Path

import pytest
from helpers import ROOT, hwbc, short_scenario

from hwbc_cli.errors import ScenarioError
from hwbc_cli.experiment.scenario import load_scenario, load_scenarios

ROBOTS = ROOT / "robots"  # the real robot: spec and MJCF names only, no engine is loaded
FULL = """\
name: ranges
robot: toro
settle_time: 1.0  # @settle_time
duration: 4.0  # @duration
evaluate: [com_pos_err, hand_r_pos_err]
steady_state_window: 1.0  # @steady_state_window
references:
  com:
    position:
      kind: step
      time: 1.0  # @references.com.position.time
      offset: [0, 0, 0.05]  # @references.com.position.offset
    orientation:
      kind: ramped_sine
      axis: [1, 0, 0]  # @references.com.orientation.axis
      amplitude_deg: 10  # @references.com.orientation.amplitude_deg
      frequency: 0.5  # @references.com.orientation.frequency
      ramp_up: 1  # @references.com.orientation.ramp_up
      hold: 1  # @references.com.orientation.hold
      ramp_down: 1  # @references.com.orientation.ramp_down
      start: 0.5  # @references.com.orientation.start
      phase_deg: 0  # @references.com.orientation.phase_deg
  hand_r:
    position:
      kind: ramped_sine
      direction: [0, 0, 1]  # @references.hand_r.position.direction
      amplitude: 0.1  # @references.hand_r.position.amplitude
      frequency: 0.5
      ramp_up: 1
      hold: 1
      ramp_down: 1
    orientation:
      kind: step
      time: 1.0
      axis: [0, 0, 1]
      angle_deg: 10  # @references.hand_r.orientation.angle_deg
loads:
  - frame: hand_r
    mass: 5.0  # @loads[0].mass
    onset: 1.0  # @loads[0].onset
controller:
  soft_weight_base: 1.0e4  # @controller.soft_weight_base
  posture_damping_reg: 0.01  # @controller.posture_damping_reg
  arm_damping_floor: 1  # @controller.arm_damping_floor
  gains:
    K_c: [1500, 1500, 3000]  # @controller.gains.K_c
    D_c: [171, 102, 0]  # @controller.gains.D_c
    K_pose: 10  # @controller.gains.K_pose
  contact:
    f_min: 50  # @controller.contact.f_min
    mu: 0.4  # @controller.contact.mu
    Q_diag: [1.0e-3, 1.0e-3, 1.0e-3, 1, 1, 1]  # @controller.contact.Q_diag
plant:
  joint_damping: 2.0  # @plant.joint_damping
  joint_friction: 5.0  # @plant.joint_friction
  joint_armature: 0.1  # @plant.joint_armature
  model_error:
    seed: 3  # @plant.model_error.seed
    mass: 0.05  # @plant.model_error.mass
    com: 0.005  # @plant.model_error.com
    inertia: 0.05  # @plant.model_error.inertia
    bodies: {torso: 1.1}  # @plant.model_error.bodies
  torque:
    lag: 0.002  # @plant.torque.lag
    delay: 1  # @plant.torque.delay
    noise: 0.1  # @plant.torque.noise
    seed: 0  # @plant.torque.seed
  sensing:
    q_noise: 1.0e-4  # @plant.sensing.q_noise
    v_noise: 1.0e-3  # @plant.sensing.v_noise
    q_quantum: 1.0e-6  # @plant.sensing.q_quantum
    v_quantum: 1.0e-6  # @plant.sensing.v_quantum
    base_noise: 1.0e-3  # @plant.sensing.base_noise
    delay: 1  # @plant.sensing.delay
    seed: 0  # @plant.sensing.seed
claims:
  - text: "a claim"
    quantity: com_pos_err
    statistic: rms
    subject: [hro]
    others: [com_over_int]
    bounds: [0, 1.0]  # @claims[0].bounds
"""


def with_value(marker: str, value: str, text: str = FULL) -> tuple[str, int]:
    """FULL with the value of the line marked `# @marker` replaced; the text and that line's number."""
    lines = text.splitlines()
    (i,) = [i for i, line in enumerate(lines) if line.endswith(f"# @{marker}")]
    key = lines[i].split(":", 1)[0]
    lines[i] = f"{key}: {value}  # @{marker}"
    return "\n".join(lines) + "\n", i + 1


# marker, the value's template ({} is the tested number), the field path of the error, the allowed
# range as the message must state it, values above the range, values below it.
FIELDS = [
    ("settle_time", "{}", "settle_time", "0 <= settle_time <= 3600 s", ["1e308", "1e6", "3600.5"], ["-1"]),
    ("duration", "{}", "duration", "0 < duration <= 3600 s", ["1e308", "1e6", "3601"], ["0", "-1"]),
    ("steady_state_window", "{}", "steady_state_window", "0 < steady_state_window <= 3600 s",
     ["1e308", "1e6"], ["0", "-1"]),
    ("references.com.position.time", "{}", "references.com.position.time", "0 <= time <= 3600 s",
     ["1e308", "1e6"], ["-1"]),
    ("references.com.position.offset", "[0, 0, {}]", "references.com.position.offset[2]",
     "-2 <= offset <= 2 m", ["1e300", "1e308", "1e6", "2.5"], ["-1e308", "-2.5"]),
    ("references.com.orientation.axis", "[{}, 0, 1]", "references.com.orientation.axis[0]",
     "-1000 <= axis <= 1000", ["1e308", "1e6"], ["-1e308"]),
    ("references.com.orientation.amplitude_deg", "{}", "references.com.orientation.amplitude_deg",
     "0 < amplitude_deg <= 180 deg", ["1e308", "1e6", "181"], ["0", "-1"]),
    ("references.com.orientation.frequency", "{}", "references.com.orientation.frequency",
     "0 < frequency <= 50 Hz", ["1e308", "1e6", "51"], ["0", "-1"]),
    ("references.com.orientation.ramp_up", "{}", "references.com.orientation.ramp_up",
     "0 <= ramp_up <= 3600 s", ["1e308", "1e6"], ["-1"]),
    ("references.com.orientation.hold", "{}", "references.com.orientation.hold",
     "0 <= hold <= 3600 s", ["1e308", "1e6"], ["-1"]),
    ("references.com.orientation.ramp_down", "{}", "references.com.orientation.ramp_down",
     "0 <= ramp_down <= 3600 s", ["1e308", "1e6"], ["-1"]),
    ("references.com.orientation.start", "{}", "references.com.orientation.start",
     "0 <= start <= 3600 s", ["1e308", "1e6"], ["-1"]),
    ("references.com.orientation.phase_deg", "{}", "references.com.orientation.phase_deg",
     "-360 <= phase_deg <= 360 deg", ["1e308", "1e6", "361"], ["-1e308", "-361"]),
    ("references.hand_r.position.direction", "[0, 0, {}]", "references.hand_r.position.direction[2]",
     "-1000 <= direction <= 1000", ["1e308", "1e6"], ["-1e308"]),
    ("references.hand_r.position.amplitude", "{}", "references.hand_r.position.amplitude",
     "0 < amplitude <= 2 m", ["1e308", "1e6", "2.01"], ["0", "-1"]),
    ("references.hand_r.orientation.angle_deg", "{}", "references.hand_r.orientation.angle_deg",
     "-180 <= angle_deg <= 180 deg", ["1e308", "1e6", "181"], ["-1e308", "-181"]),
    ("loads[0].mass", "{}", "loads[0].mass", "0 < mass <= 200 kg", ["1e308", "1e6", "201"], ["0", "-1"]),
    ("loads[0].onset", "{}", "loads[0].onset", "0 <= onset <= 3600 s", ["1e308", "1e6"], ["-1"]),
    ("controller.soft_weight_base", "{}", "controller.soft_weight_base",
     "1e-06 <= soft_weight_base <= 1e+06", ["1e308", "1e7"], ["0", "-1", "1e-7"]),
    ("controller.posture_damping_reg", "{}", "controller.posture_damping_reg",
     "0 <= posture_damping_reg <= 10", ["1e308", "1e6", "11"], ["-1"]),
    ("controller.arm_damping_floor", "{}", "controller.arm_damping_floor",
     "0 <= arm_damping_floor <= 100", ["1e308", "1e6", "101"], ["-1"]),
    ("controller.gains.K_c", "[{}, 1500, 3000]", "controller.gains.K_c[0]",
     "0 < K_c <= 1e+06 N/m or N·m/rad", ["1e308", "1e7"], ["0", "-1"]),
    ("controller.gains.D_c", "[171, {}, 0]", "controller.gains.D_c[1]",
     "0 <= D_c <= 1e+06 N·s/m or N·m·s/rad", ["1e308", "1e7"], ["-1"]),
    ("controller.gains.K_pose", "{}", "controller.gains.K_pose", "0 < K_pose <= 1e+06",
     ["1e308", "1e7"], ["0", "-1"]),
    ("controller.contact.f_min", "{}", "controller.contact.f_min", "0 <= f_min <= 1962 N",
     ["1e308", "1e6", "1963"], ["-1"]),
    ("controller.contact.mu", "{}", "controller.contact.mu", "0 < mu <= 10", ["1e308", "1e6", "11"],
     ["0", "-1"]),
    ("controller.contact.Q_diag", "[1.0e-3, 1.0e-3, 1.0e-3, {}, 1, 1]", "controller.contact.Q_diag[3]",
     "1e-06 <= Q_diag <= 1e+06", ["1e308", "1e7"], ["0", "-1", "1e-7"]),
    ("plant.joint_damping", "{}", "plant.joint_damping", "0 <= joint_damping <= 1000 N·m·s/rad",
     ["1e308", "1e6", "1001"], ["-1"]),
    ("plant.joint_friction", "{}", "plant.joint_friction", "0 <= joint_friction <= 1000 N·m",
     ["1e308", "1e6", "1001"], ["-1"]),
    ("plant.joint_armature", "{}", "plant.joint_armature", "0 <= joint_armature <= 100 kg·m²",
     ["1e308", "1e6", "101"], ["-1"]),
    ("plant.model_error.seed", "{}", "plant.model_error.seed", "0 <= seed <= 4294967295",
     ["1e308", "4294967296"], ["-1"]),
    ("plant.model_error.mass", "{}", "plant.model_error.mass", "0 <= mass <= 1", ["1e308", "1e6", "1.5"],
     ["-1"]),
    ("plant.model_error.com", "{}", "plant.model_error.com", "0 <= com <= 1 m", ["1e308", "1e6", "1.5"],
     ["-1"]),
    ("plant.model_error.inertia", "{}", "plant.model_error.inertia", "0 <= inertia <= 1",
     ["1e308", "1e6", "1.5"], ["-1"]),
    ("plant.model_error.bodies", "{{torso: {}}}", "plant.model_error.bodies.torso", "0.1 <= torso <= 10",
     ["1e308", "1e6", "11"], ["0", "-1", "0.05"]),
    ("plant.torque.lag", "{}", "plant.torque.lag", "0 <= lag <= 0.1 s", ["1e308", "1e6", "1"], ["-1"]),
    ("plant.torque.delay", "{}", "plant.torque.delay", "0 <= delay <= 100 control periods",
     ["1e308", "1e6", "101"], ["-1"]),
    ("plant.torque.noise", "{}", "plant.torque.noise", "0 <= noise <= 1000 N·m", ["1e308", "1e6", "1001"],
     ["-1"]),
    ("plant.torque.seed", "{}", "plant.torque.seed", "0 <= seed <= 4294967295", ["1e308", "4294967296"],
     ["-1"]),
    ("plant.sensing.q_noise", "{}", "plant.sensing.q_noise", "0 <= q_noise <= 3.14159 rad",
     ["1e308", "1e6", "3.2"], ["-1"]),
    ("plant.sensing.v_noise", "{}", "plant.sensing.v_noise", "0 <= v_noise <= 100 rad/s",
     ["1e308", "1e6", "101"], ["-1"]),
    ("plant.sensing.q_quantum", "{}", "plant.sensing.q_quantum", "q_quantum <= 3.14159 rad",
     ["1e308", "1e6", "3.2"], ["-1", "1e-12", "5e-324"]),
    ("plant.sensing.v_quantum", "{}", "plant.sensing.v_quantum", "v_quantum <= 100 rad/s",
     ["1e308", "1e6", "101"], ["-1", "1e-12", "5e-324"]),
    ("plant.sensing.base_noise", "{}", "plant.sensing.base_noise", "0 <= base_noise <= 3.14159 rad",
     ["1e308", "1e6", "3.2"], ["-1"]),
    ("plant.sensing.delay", "{}", "plant.sensing.delay", "0 <= delay <= 100 control periods",
     ["1e308", "1e6", "101"], ["-1"]),
    ("plant.sensing.seed", "{}", "plant.sensing.seed", "0 <= seed <= 4294967295", ["1e308", "4294967296"],
     ["-1"]),
    ("claims[0].bounds", "[0, {}]", "claims[0].bounds[1]", "0 <= bounds <= 1000", ["1e308", "1e6", "1001"],
     []),
    ("claims[0].bounds", "[{}, 1.0]", "claims[0].bounds[0]", "0 <= bounds <= 1000", [], ["-1", "-1e308"]),
]  # fmt: skip
NON_FINITE = [".nan", ".NaN", ".inf", "-.inf", "1e999", "1.0e999", "nan", "inf", "'1.0'"]

OUT_OF_RANGE = [
    pytest.param(marker, template.format(v), path, allowed, id=f"{path}={v}")
    for marker, template, path, allowed, high, low in FIELDS
    for v in (*high, *low)
]
NOT_A_NUMBER = [
    pytest.param(marker, template.format(v), path, id=f"{path}={v}")
    for marker, template, path, _, _, _ in FIELDS
    for v in NON_FINITE
]


def load_text(tmp_path: Path, text: str, name: str = "s.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return load_scenario(path, ROBOTS)


def problems(tmp_path: Path, text: str) -> list[str]:
    with pytest.raises(ScenarioError) as info:
        load_text(tmp_path, text)
    assert str(info.value) == "\n".join(info.value.problems)
    return list(info.value.problems)


def test_the_full_scenario_is_valid_and_every_marked_number_is_tested(tmp_path):
    s = load_text(tmp_path, FULL)
    assert s.plant.sensing.q_quantum == 1e-6 and s.claims[0].high == 1.0 and s.loads[0].mass == 5.0
    markers = {line.rsplit("# @", 1)[1] for line in FULL.splitlines() if "# @" in line}
    assert markers == {f[0] for f in FIELDS}


@pytest.mark.parametrize("marker, value, path, allowed", OUT_OF_RANGE)
def test_a_number_out_of_its_range_is_one_error_naming_line_field_and_range(
    tmp_path, marker, value, path, allowed
):
    text, line = with_value(marker, value)
    found = problems(tmp_path, text)
    assert len(found) == 1, found  # no follow-up errors from the bad value
    msg = found[0]
    assert msg.startswith(f"{tmp_path / 's.yaml'}:{line}: {path}: "), msg
    assert "must be" in msg and allowed in msg, msg


@pytest.mark.parametrize("marker, value, path", NOT_A_NUMBER)
def test_a_non_finite_or_non_number_is_one_error_naming_line_and_field(tmp_path, marker, value, path):
    text, line = with_value(marker, value)
    found = problems(tmp_path, text)
    assert len(found) == 1, found
    assert found[0].startswith(f"{tmp_path / 's.yaml'}:{line}: {path}: "), found[0]
    assert "must be a finite number" in found[0] or "expected a number, got a string" in found[0], found[0]


@pytest.mark.parametrize(
    "marker, value, path",
    [
        ("plant.model_error.seed", "1.5", "plant.model_error.seed"),
        ("plant.torque.delay", "0.5", "plant.torque.delay"),
        ("plant.sensing.seed", "2.5", "plant.sensing.seed"),
    ],
)
def test_seeds_and_delays_are_whole_numbers(tmp_path, marker, value, path):
    text, line = with_value(marker, value)
    (msg,) = problems(tmp_path, text)
    assert msg.startswith(f"{tmp_path / 's.yaml'}:{line}: {path}: {value} must be a whole number ("), msg


BOUNDARIES = [
    ("settle_time", "3600"), ("settle_time", "0"), ("duration", "3600"), ("steady_state_window", "4"),
    ("references.com.position.offset", "[2, -2, 2]"), ("references.com.orientation.axis", "[1000, -1000, 1]"),
    ("references.com.orientation.axis", "[1.0e-6, 0, 0]"), ("references.com.orientation.amplitude_deg", "180"),
    ("references.com.orientation.frequency", "50"), ("references.com.orientation.phase_deg", "-360"),
    ("references.com.orientation.ramp_up", "3600"), ("references.hand_r.position.amplitude", "2"),
    ("references.hand_r.orientation.angle_deg", "-180"), ("loads[0].mass", "200"),
    ("controller.soft_weight_base", "1.0e-6"), ("controller.soft_weight_base", "1.0e6"),
    ("controller.posture_damping_reg", "10"), ("controller.arm_damping_floor", "100"), ("controller.arm_damping_floor", "0"),
    ("controller.gains.K_c", "[1.0e6, 1.0e6, 1.0e6]"),
    ("controller.contact.f_min", "1962"), ("controller.contact.mu", "10"),
    ("controller.contact.Q_diag", "[1.0e-6, 1.0e-6, 1.0e-6, 1.0e6, 1.0e6, 1.0e6]"),
    ("plant.joint_damping", "1000"), ("plant.joint_friction", "1000"), ("plant.joint_armature", "100"),
    ("plant.model_error.seed", "4294967295"), ("plant.model_error.mass", "1"), ("plant.model_error.com", "1"),
    ("plant.model_error.bodies", "{torso: 10, pelvis: 0.1}"), ("plant.torque.lag", "0.1"),
    ("plant.torque.delay", "100"), ("plant.torque.noise", "1000"), ("plant.sensing.q_noise", "3.14159"),
    ("plant.sensing.q_quantum", "0"), ("plant.sensing.q_quantum", "1.0e-9"), ("plant.sensing.v_quantum", "100"),
    ("plant.sensing.delay", "100"), ("plant.sensing.seed", "0"), ("claims[0].bounds", "[1000, 1000]"),
]  # fmt: skip


@pytest.mark.parametrize("marker, value", BOUNDARIES, ids=[f"{m}={v}" for m, v in BOUNDARIES])
def test_the_boundary_values_are_accepted(tmp_path, marker, value):
    text, _ = with_value(marker, value)
    load_text(tmp_path, text)


def test_times_at_the_longest_duration_are_accepted_up_to_its_end(tmp_path):
    text, _ = with_value("duration", "3600")
    text, _ = with_value("references.com.position.time", "3599.999", text)
    text, _ = with_value("loads[0].onset", "3599.999", text)
    s = load_text(tmp_path, text)
    assert s.duration == 3600.0 and s.loads[0].onset == 3599.999
    text, line = with_value("loads[0].onset", "3600", text)
    (msg,) = problems(tmp_path, text)
    assert msg.startswith(f"{tmp_path / 's.yaml'}:{line}: loads[0].onset: 3600 s is not before the end"), msg


def test_huge_direction_components_normalise_without_overflow(tmp_path):
    text, _ = with_value("references.hand_r.position.direction", "[1000, 0, 1000]")
    s = load_text(tmp_path, text)
    assert s.references["hand_r"].position.direction == pytest.approx((2**-0.5, 0.0, 2**-0.5))
    text, line = with_value("references.hand_r.position.direction", "[1.0e-7, 0, 0]")
    (msg,) = problems(tmp_path, text)
    assert msg.startswith(f"{tmp_path / 's.yaml'}:{line}: references.hand_r.position.direction: "), msg
    assert "must be a non-zero vector" in msg, msg


# -- every problem of a file ---------------------------------------------------------------------------


def test_every_problem_of_a_file_is_reported_in_file_order(tmp_path):
    text, l1 = with_value("duration", "1e6")
    text, l2 = with_value("references.com.position.offset", "[0, 0, 1e300]", text)
    text, l3 = with_value("controller.contact.Q_diag", "[1, 1, 1, 1, 1, 1e308]", text)
    text, l4 = with_value("plant.sensing.delay", "1.5", text)
    text = text.replace("robot: toro", "robot: toro\ncolour: red")  # line 3: every marked line moves by 1
    text = text.replace("    quantity: com_pos_err", "    quantity: com_pos_er")
    found = problems(tmp_path, text)
    f = tmp_path / "s.yaml"
    expected = [
        f"{f}:3: colour: unknown key",
        f"{f}:{l1 + 1}: duration: 1e+06 must be <= 3600",
        f"{f}:{l2 + 1}: references.com.position.offset[2]: 1e+300 must be <= 2",
        f"{f}:{l3 + 1}: controller.contact.Q_diag[5]: 1e+308 must be <= 1e+06",
        f"{f}:{l4 + 1}: plant.sensing.delay: 1.5 must be a whole number",
        f"{f}:{len(text.splitlines()) - 4}: claims[0].quantity: 'com_pos_er' is not one of com_pos_err, hand_r",
    ]
    assert len(found) == len(expected), found
    for msg, start in zip(found, expected, strict=True):
        assert msg.startswith(start), (msg, start)


def test_a_bad_robot_or_duration_does_not_hide_the_other_sections(tmp_path):
    text = FULL.replace("robot: toro", "robot: torro")
    text, line = with_value("loads[0].mass", "1e308", text)
    found = problems(tmp_path, text)
    assert [m.split(": ", 2)[1] for m in found] == ["robot", "loads[0].mass"], found
    assert "unknown robot 'torro'" in found[0] and f"s.yaml:{line}: loads[0].mass" in found[1], found
    text, _ = with_value("duration", "1e308")  # times are still checked, but not against a bad end
    text, line = with_value("references.com.position.time", "-1", text)
    found = problems(tmp_path, text)
    assert [m.split(": ", 2)[1] for m in found] == ["duration", "references.com.position.time"], found


def test_missing_keys_come_after_the_bad_keys_of_their_line(tmp_path):
    block = (
        "    position:\n      kind: step\n      time: 1.0  # @references.com.position.time\n"
        "      offset: [0, 0, 0.05]  # @references.com.position.offset\n"
    )
    assert block in FULL
    text = FULL.replace(block, "    position: {kind: step, time: 1.0, ofset: [0, 0, 1]}\n")
    found = problems(tmp_path, text)
    assert [m.split(": ", 2)[1] for m in found] == [
        "references.com.position.ofset",
        "references.com.position.offset",
    ], found
    assert "unknown key" in found[0] and "required key missing" in found[1], found


def test_a_batch_reports_the_problems_of_every_file_in_order(tmp_path):
    a = tmp_path / "a.yaml"
    a.write_text(with_value("duration", "1e308")[0])
    b = tmp_path / "b.yaml"
    b.write_text(with_value("loads[0].mass", "1e308")[0].replace("name: ranges", "name: ranges_b"))
    with pytest.raises(ScenarioError) as info:
        load_scenarios([b, tmp_path / "missing.yaml", a], ROBOTS)
    found = info.value.problems
    assert len(found) == 3, found
    assert found[0].startswith(f"{b}:") and "loads[0].mass" in found[0], found
    assert found[1] == f"{tmp_path / 'missing.yaml'}: no such file", found
    assert found[2].startswith(f"{a}:") and "duration" in found[2], found


# -- at the command line ---------------------------------------------------------------------------------


def _error_lines(stderr: str) -> list[str]:
    lines = [line for line in stderr.splitlines() if line.strip()]
    assert all(line.startswith("error: ") for line in lines) and "Traceback" not in stderr, stderr
    return lines


@pytest.mark.parametrize(
    "old, new, marker, field, allowed",
    [
        ("duration: 1.5", "duration: 1e308", "duration:", "duration", "(0 < duration <= 3600 s"),
        (
            "settle_time: 0.5",
            "settle_time: 1e308",
            "settle_time:",
            "settle_time",
            "(0 <= settle_time <= 3600 s",
        ),
        ("duration: 1.5", "duration: 1e6", "duration:", "duration", "(0 < duration <= 3600 s"),
        (
            "robot: toro",
            "robot: toro\nloads: [{frame: hand_r, mass: 1e308}]",
            "loads:",
            "loads[0].mass",
            "(0 < mass <= 200 kg",
        ),
        (
            "[0.0, 0.0, 0.05]",
            "[0.0, 0.0, 1e300]",
            "    position:",
            "references.com.position.offset[2]",
            "(-2 <= offset <= 2 m",
        ),
        (
            "robot: toro",
            "robot: toro\ncontroller: {contact: {f_min: 1e308, mu: 1e308}}",
            "controller:",
            "controller.contact.f_min",
            "(0 <= f_min <= 1962 N",
        ),
    ],
)
def test_run_refuses_an_absurd_number_with_an_error_line_and_writes_nothing(
    tmp_path, old, new, marker, field, allowed
):
    bad = short_scenario(tmp_path, **{old: new})
    out = tmp_path / "out"
    res = hwbc("run", str(bad), "--variant", "hro", "--out", str(out))
    assert res.returncode == 2, res.stderr
    found = _error_lines(res.stderr)
    assert len(found) == (2 if "mu: 1e308" in new else 1), found  # f_min and mu: one line each
    at = next(i for i, text in enumerate(bad.read_text().splitlines(), 1) if text.startswith(marker))
    assert found[0].startswith(f"error: {bad}:{at}: {field}: "), found
    assert allowed in found[0], found
    if len(found) == 2:
        assert found[1].startswith(f"error: {bad}:{at}: controller.contact.mu: 1e+308 must be <= 10 ("), found
    assert not out.exists()


def test_validate_prints_one_error_line_per_problem_in_file_order(tmp_path):
    bad = short_scenario(
        tmp_path,
        **{
            "settle_time: 0.5": "settle_time: -1",
            "duration: 1.5": "duration: 1e6",
            "[0.0, 0.0, 0.05]": "[0.0, 0.0, 1e300]",
        },
    )
    lines_of = {t.split(":")[0].strip(): i for i, t in enumerate(bad.read_text().splitlines(), 1)}
    for cmd in (["validate", str(bad)], ["run", str(bad), "--out", str(tmp_path / "out")]):
        res = hwbc(*cmd)
        assert res.returncode == 2, res.stderr
        found = _error_lines(res.stderr)
        assert [line.split(": ", 3)[1:3] for line in found] == [
            [f"{bad}:{lines_of['settle_time']}", "settle_time"],
            [f"{bad}:{lines_of['duration']}", "duration"],
            [f"{bad}:{lines_of['position']}", "references.com.position.offset[2]"],
        ], found
    assert not (tmp_path / "out").exists()


def test_validate_accepts_the_longest_duration(tmp_path):
    edge = short_scenario(
        tmp_path, **{"duration: 1.5": "duration: 3600", "settle_time: 0.5": "settle_time: 3600"}
    )
    res = hwbc("validate", str(edge))
    assert res.returncode == 0, res.stderr
    assert ": ok (com_step, toro, " in res.stdout and "3600 s)" in res.stdout, res.stdout
