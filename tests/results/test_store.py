"""The results store: atomic writes under names no other writer uses, summaries of one robot only."""

from __future__ import annotations

import json
import multiprocessing as mp
from pathlib import Path

import pandas as pd
from helpers import copy_robot, hwbc, short_scenario

from hwbc_cli.experiment.scenario import load_scenario
from hwbc_cli.results import store
from hwbc_cli.results.store import scenario_hash, temporary_name, write_atomic

WRITES = 2000


def _writer(path: str, tag: int, start) -> None:  # type: ignore[no-untyped-def]
    """A spawned writer that claims the same host and pid as its sibling (as two hosts sharing a
    folder may): WRITES atomic writes of one file. Exits 1 if a write failed."""
    store._writer_id = lambda: "host-4242"
    start.wait()  # both write at the same time
    try:
        for k in range(WRITES):
            write_atomic(Path(path), f"{tag} {k} " + "x" * 20_000 + "\n")
    except Exception as exc:
        print(f"{type(exc).__name__}: {exc}")
        raise SystemExit(1) from None


def test_two_processes_with_one_pid_never_collide_on_a_temporary_name(tmp_path):
    """Two writers that share host and pid write one file at the same time while this process reads
    it: every read is one whole write (with a shared temporary name one writer publishes the other's
    half-written file, or finds its own gone), and neither writer fails."""
    target = tmp_path / "summary.csv"
    ctx = mp.get_context("spawn")
    start = ctx.Barrier(3)
    procs = [ctx.Process(target=_writer, args=(str(target), tag, start)) for tag in (1, 2)]
    for p in procs:
        p.start()
    start.wait(timeout=120)
    reads, torn = 0, 0
    while any(p.is_alive() for p in procs):
        try:
            text = target.read_text()
        except FileNotFoundError:  # before the first write
            continue
        reads += 1
        torn += not text.endswith(" " + "x" * 20_000 + "\n") or len(text.split(" ")) != 3
    for p in procs:
        p.join(timeout=120)
    assert [p.exitcode for p in procs] == [0, 0]
    assert reads > 100 and not torn, f"{torn} of {reads} reads saw a half-written file"
    assert [p.name for p in tmp_path.iterdir()] == ["summary.csv"]  # no temporary file left


def test_temporary_names_differ_for_the_same_host_and_pid(tmp_path):
    names = {temporary_name(tmp_path / "run.json") for _ in range(100)}
    assert len(names) == 100
    assert all(n.parent == tmp_path and n.name.startswith(".run.json.tmp-") for n in names)


def test_a_results_folder_never_mixes_runs_of_two_robots(tmp_path):
    """The same scenario run on toro and, with --robot, on a copy of it: the summary holds the runs of
    the last robot only, and says why the other's folder is left out."""
    robots = copy_robot(tmp_path / "robots", "toro2")
    env = {"HWBC_ROBOTS": str(robots)}
    scenario = short_scenario(
        tmp_path, **{"variants: [int_over_com, com_over_int, hro]": "variants: [int_over_com, hro]"}
    )
    out = tmp_path / "out"
    assert hwbc("run", str(scenario), "--out", str(out), env=env).returncode == 0
    first = pd.read_csv(out / "com_step" / "summary.csv")
    assert set(first["variant"]) == {"int_over_com", "hro"}
    res = hwbc("run", str(scenario), "--robot", "toro2", "--variant", "hro", "--out", str(out), env=env)
    assert res.returncode == 0, res.stderr
    summary = pd.read_csv(out / "com_step" / "summary.csv")
    assert set(summary["variant"]) == {"hro"}
    assert (
        "int_over_com left out of summary.csv: from another configuration of com_step (robot toro)"
        in res.stderr
    )
    info = json.loads((out / "com_step" / "hro" / "run.json").read_text())
    assert info["robot"] == "toro2" and info["scenario"]["robot"] == "toro2"
    # the hash covers the robot's name and files: same files under another name differ, and so do
    # the same name with edited files
    a = load_scenario(scenario, robots)
    b = load_scenario(scenario, robots, robot="toro2")
    assert a.robot_digest != b.robot_digest and scenario_hash(a) != scenario_hash(b)
    spec = robots / "toro" / "robot.yaml"
    spec.write_text(spec.read_text().replace("r_hip_z: 130.0", "r_hip_z: 131.0"))
    assert scenario_hash(load_scenario(scenario, robots)) != scenario_hash(a)


def test_a_new_run_removes_the_videos_made_of_the_old_one(tmp_path):
    """hwbc render writes video.mp4 and contacts.png next to a run (and a scenario's side-by-side
    video.mp4): a rerun removes them, so no video shows other data than its folder holds."""
    scenario = load_scenario(short_scenario(tmp_path))
    s = store.ResultsStore(tmp_path / "out")
    run = s.run_dir(scenario.name, "hro")
    run.mkdir(parents=True)
    stale = [run / "video.mp4", run / "contacts.png", run.parent / "video.mp4", run.parent / "preview.gif"]
    for f in stale:
        f.write_bytes(b"old")
    s.begin(scenario, "hro").close()
    assert [f.exists() for f in stale] == [False, False, False, True]  # a preview is made on purpose
