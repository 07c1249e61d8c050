"""End to end: the `silp-env` binary's rollouts open in the official MCAP reader, and
its `check` command reports sane numbers.

The binary is found via ``SILP_ENV_BIN``, else ``$CARGO_TARGET_DIR/{release,debug}/silp-env``,
else ``target/{release,debug}/silp-env`` in the repository, else the project's shared
target dir ``~/.cache/silp/target``. Build it with
``cargo build --release -p silp-env-cli``.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import xml.etree.ElementTree as ET
from collections import Counter
from pathlib import Path
from typing import Any

import pytest
from mcap.reader import make_reader

REPO = Path(__file__).resolve().parents[2]

EXPECTED_CHANNELS = {
    "/robot_description": "std_msgs/msg/String",
    "/scene": "foxglove.SceneUpdate",
    "/arm": "foxglove.SceneUpdate",
    "/tf": "foxglove.FrameTransforms",
    "/ee": "foxglove.PoseInFrame",
    "/joint_states": "sensor_msgs/msg/JointState",
    "/step": "silp.Step",
    "/episode": "silp.Episode",
}
PER_EPISODE = {"/scene", "/episode"}
ONCE = {"/robot_description"}

SUMMARY = re.compile(
    r"^(?P<episodes>\d+) episodes, (?P<steps>\d+) steps, success rate (?P<rate>[0-9.]+) "
    r"\((?P<successes>\d+)/(?P=episodes)\), (?P<collisions>\d+) collisions -> (?P<out>.+) \([0-9.]+ s\)$"
)


def _find_binary() -> Path | None:
    explicit = os.environ.get("SILP_ENV_BIN")
    if explicit:
        return Path(explicit)
    roots = []
    if os.environ.get("CARGO_TARGET_DIR"):
        roots.append(Path(os.environ["CARGO_TARGET_DIR"]))
    roots += [REPO / "target", Path.home() / ".cache" / "silp" / "target"]
    for root in roots:
        for profile in ("release", "debug"):
            candidate = root / profile / "silp-env"
            if candidate.is_file() and os.access(candidate, os.X_OK):
                return candidate
    return None


@pytest.fixture(scope="module")
def binary() -> Path:
    path = _find_binary()
    if path is None:
        pytest.skip(
            "silp-env binary not built: run `cargo build --release -p silp-env-cli` "
            "(with CARGO_TARGET_DIR set as for the build) or set SILP_ENV_BIN"
        )
    assert path.is_file(), f"SILP_ENV_BIN={path} does not exist"
    return path


def run(binary: Path, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [str(binary), *args], capture_output=True, text=True, timeout=300, check=False
    )


def validate(value: Any, schema: dict[str, Any], where: str = "$") -> None:
    """Checks `value` against the JSON Schema subset the writer uses (type, properties,
    required, items, minItems/maxItems, minimum/maximum, oneOf/const). Unlike the
    Foxglove schemas, keys not declared in `properties` are rejected, to catch typos."""
    if "oneOf" in schema:
        hits = 0
        for alt in schema["oneOf"]:
            try:
                validate(value, alt, where)
                hits += 1
            except AssertionError:
                pass
        assert hits == 1, f"{where}: {value!r} matches {hits} of oneOf"
    if "const" in schema:
        assert value == schema["const"], f"{where}: {value!r} != const {schema['const']!r}"
    kind = schema.get("type")
    if kind == "object":
        assert isinstance(value, dict), f"{where}: expected object, got {value!r}"
        props = schema.get("properties", {})
        for key in schema.get("required", []):
            assert key in value, f"{where}: missing required {key!r}"
        for key, item in value.items():
            assert key in props, f"{where}: key {key!r} not in the schema"
            validate(item, props[key], f"{where}.{key}")
    elif kind == "array":
        assert isinstance(value, list), f"{where}: expected array, got {value!r}"
        assert len(value) >= schema.get("minItems", 0), where
        assert len(value) <= schema.get("maxItems", len(value)), where
        if "items" in schema:
            for i, item in enumerate(value):
                validate(item, schema["items"], f"{where}[{i}]")
    elif kind in ("number", "integer"):
        assert isinstance(value, (int, float)) and not isinstance(value, bool), f"{where}: {value!r}"
        if kind == "integer":
            assert isinstance(value, int), f"{where}: {value!r} is not an integer"
        assert value >= schema.get("minimum", value), f"{where}: {value} < minimum"
        assert value <= schema.get("maximum", value), f"{where}: {value} > maximum"
    elif kind == "string":
        assert isinstance(value, str), f"{where}: expected string, got {value!r}"
    elif kind == "boolean":
        assert isinstance(value, bool), f"{where}: expected boolean, got {value!r}"


def read_mcap(path: Path) -> tuple[Any, list[tuple[str, int, dict[str, Any]]]]:
    """The summary and every message as (topic, log_time, decoded JSON), schema-checked."""
    with path.open("rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None, "the file has a summary section"
        schemas = {sid: json.loads(s.data) for sid, s in summary.schemas.items()}
        messages = []
        for schema, channel, message in reader.iter_messages():
            assert schema is not None, f"{channel.topic} has a schema"
            payload = json.loads(message.data)
            validate(payload, schemas[schema.id], channel.topic)
            messages.append((channel.topic, message.log_time, payload))
    return summary, messages


def rollout(binary: Path, out: Path, *extra: str) -> re.Match[str]:
    proc = run(binary, "rollout", "--out", str(out), *extra)
    assert proc.returncode == 0, proc.stderr
    line = proc.stdout.strip()
    assert "\n" not in line, f"one summary line expected, got {proc.stdout!r}"
    match = SUMMARY.match(line)
    assert match, f"unexpected summary line {line!r}"
    return match


def test_rollout_opens_in_the_official_reader_with_consistent_counts(binary: Path, tmp_path: Path) -> None:
    out = tmp_path / "rollout.mcap"
    summary_line = rollout(binary, out, "--task", "2", "--episodes", "3", "--seed", "5", "--max-steps", "20")
    episodes, steps = int(summary_line["episodes"]), int(summary_line["steps"])
    assert episodes == 3 and 3 <= steps <= 60
    assert summary_line["out"] == str(out)

    summary, messages = read_mcap(out)
    channels = {c.topic: c for c in summary.channels.values()}
    assert {t: summary.schemas[c.schema_id].name for t, c in channels.items()} == EXPECTED_CHANNELS
    for c in channels.values():
        assert c.message_encoding == "json"
        schema = summary.schemas[c.schema_id]
        assert schema.encoding == "jsonschema"
        assert json.loads(schema.data)["title"] == schema.name

    expected = {t: 1 if t in ONCE else episodes if t in PER_EPISODE else steps for t in EXPECTED_CHANNELS}
    stats = summary.statistics
    assert {summary.channels[cid].topic: n for cid, n in stats.channel_message_counts.items()} == expected
    assert Counter(topic for topic, _, _ in messages) == expected
    assert stats.message_count == len(messages)

    times = [t for _, t, _ in messages]
    assert times == sorted(times) and all(t % 100_000_000 == 0 for t in times)
    step_msgs = [m for topic, _, m in messages if topic == "/step"]
    episode_msgs = [m for topic, _, m in messages if topic == "/episode"]
    assert sum(m["collided"] for m in step_msgs) == int(summary_line["collisions"])
    assert sum(m["success"] for m in episode_msgs) == int(summary_line["successes"])
    assert sum(m["steps"] for m in episode_msgs) == steps
    assert [m["episode"] for m in episode_msgs] == list(range(episodes))

    scene = next(m for topic, _, m in messages if topic == "/scene")
    assert [e["id"] for e in scene["entities"]] == ["table", "obstacle", "goal", "start", "workspace"]
    assert all(e["frame_id"] == "base" for e in scene["entities"])
    ee = next(m for topic, _, m in messages if topic == "/ee")
    assert ee["frame_id"] == "base"
    joints = next(m for topic, _, m in messages if topic == "/joint_states")
    assert len(joints["name"]) == len(joints["position"]) == 6
    # The URDF on /robot_description has the links /tf places and the joints /joint_states
    # names, in standard URDF geometry (what Foxglove's URDF layer draws).
    urdf = ET.fromstring(next(m for topic, _, m in messages if topic == "/robot_description")["data"])
    links = [link.get("name") for link in urdf.iter("link")]
    revolute = [j.get("name") for j in urdf.iter("joint") if j.get("type") == "revolute"]
    assert revolute == joints["name"]
    assert {shape.tag for geometry in urdf.iter("geometry") for shape in geometry} == {"sphere", "cylinder", "box"}
    tf = next(m for topic, _, m in messages if topic == "/tf")["transforms"]
    assert [t["child_frame_id"] for t in tf] == links
    assert [t["parent_frame_id"] for t in tf] == ["base", *links[:-1]]

    with out.open("rb") as f:
        metadata = {m.name: m.metadata for m in make_reader(f).iter_metadata()}
    assert metadata["silp.rollout"]["task"] == "task2"
    assert metadata["silp.rollout"]["seed"] == "5"


def test_same_seed_gives_the_same_rollout(binary: Path, tmp_path: Path) -> None:
    args = ("--task", "3", "--episodes", "2", "--max-steps", "15")
    runs = []
    for name, seed in (("a", "9"), ("b", "9"), ("c", "10")):
        out = tmp_path / f"{name}.mcap"
        rollout(binary, out, *args, "--seed", seed)
        runs.append(read_mcap(out)[1])
    assert runs[0] == runs[1]
    assert runs[0] != runs[2]


def test_unknown_task_lists_the_valid_tasks(binary: Path, tmp_path: Path) -> None:
    proc = run(binary, "rollout", "--task", "7", "--out", str(tmp_path / "x.mcap"))
    assert proc.returncode != 0
    assert "unknown task" in proc.stderr and "1, 2, 3" in proc.stderr, proc.stderr
    assert not (tmp_path / "x.mcap").exists()


def test_unknown_policy_lists_the_valid_policies(binary: Path, tmp_path: Path) -> None:
    proc = run(binary, "rollout", "--task", "1", "--policy", "greedy", "--out", str(tmp_path / "x.mcap"))
    assert proc.returncode != 0
    assert "valid: random, prm, or a path to an actor .safetensors file" in proc.stderr, proc.stderr


@pytest.mark.parametrize("k", ["0", "1001", str(2**40), str(2**62)])
def test_bad_prm_sizes_fail_before_the_output_is_touched(binary: Path, tmp_path: Path, k: str) -> None:
    out = tmp_path / "x.mcap"
    out.write_bytes(b"a previous file")
    proc = run(binary, "rollout", "--task", "2", "--episodes", "2", "--policy", "prm", "--prm-k", k, "--out", str(out))
    assert proc.returncode == 1 and "panicked" not in proc.stderr, proc.stderr
    assert "MAX_PRM_K" in proc.stderr, proc.stderr
    assert out.read_bytes() == b"a previous file"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.mcap"], "no temporary file left"


@pytest.mark.parametrize("episodes", ["1000001", "18446744073709551615"])
def test_too_many_episodes_fail_before_the_output_is_touched(binary: Path, tmp_path: Path, episodes: str) -> None:
    out = tmp_path / "x.mcap"
    out.write_bytes(b"a previous file")
    proc = run(binary, "rollout", "--task", "2", "--episodes", episodes, "--out", str(out))
    assert proc.returncode == 1 and "panicked" not in proc.stderr, proc.stderr
    assert "MAX_ROLLOUT_EPISODES" in proc.stderr, proc.stderr
    assert out.read_bytes() == b"a previous file"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.mcap"], "no temporary file left"


def test_unwritable_output_fails_naming_the_path(binary: Path) -> None:
    proc = run(binary, "rollout", "--task", "1", "--episodes", "1", "--out", "/nonexistent/dir/x.mcap")
    assert proc.returncode != 0
    assert "/nonexistent/dir/x.mcap" in proc.stderr, proc.stderr


def test_check_json_reports_rates_and_backend_agreement(binary: Path) -> None:
    proc = run(binary, "check", "--episodes", "4", "--points", "300", "--seed", "3", "--backend", "parry", "--json")
    assert proc.returncode == 0, proc.stderr
    report = json.loads(proc.stdout)
    assert [t["task"] for t in report["tasks"]] == ["task1", "task2", "task3"]
    for t in report["tasks"]:
        sampler = t["sampler"]
        assert 0.0 < sampler["acceptance_rate"] <= 1.0
        assert sampler["accepted"] == 4
        rejected = sum(v for k, v in sampler.items() if k not in ("draws", "accepted", "acceptance_rate"))
        assert sampler["draws"] == sampler["accepted"] + rejected
        for region in t["reachability"].values():
            assert 0.0 <= region["fraction"] <= 1.0 and region["points"] == 300
        actions = t["random_actions"]
        assert actions["steps"] > 0 and 0.0 <= actions["collision_rate"] <= 1.0
        agreement = t["backend_agreement"]
        assert agreement["backend"] == "parry"
        assert agreement["configurations"] > actions["steps"]
        assert agreement["disagreements"] == 0
    assert set(report["tasks"][0]["reachability"]) == {"start_region", "goal_region"}
    assert set(report["tasks"][1]["reachability"]) == {"workspace"}


def test_check_table_for_one_task(binary: Path) -> None:
    proc = run(binary, "check", "--task", "1", "--episodes", "2", "--points", "100")
    assert proc.returncode == 0, proc.stderr
    assert "acceptance rate" in proc.stdout and "task1" in proc.stdout
    assert "task2" not in proc.stdout


def test_prm_policy_reaches_most_goals(binary: Path, tmp_path: Path) -> None:
    out = tmp_path / "prm.mcap"
    proc = run(binary, "rollout", "--task", "2", "--episodes", "20", "--seed", "3", "--policy", "prm", "--prm-samples", "300", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    m = re.search(r"path found in (\d+)/20 episodes", proc.stdout)
    assert m is not None, proc.stdout
    assert int(m.group(1)) >= 16, proc.stdout
    # A found path is executed collision-free to the goal.
    s = re.search(r"success rate [0-9.]+ \((\d+)/20\), (\d+) collisions", proc.stdout)
    assert s is not None and int(s.group(1)) >= int(m.group(1)) - 1 and int(s.group(2)) == 0, proc.stdout


def test_record_mcap_of_listed_draws_shows_their_goals(tmp_path: Path) -> None:
    import numpy as np

    import silp

    out = tmp_path / "draws.mcap"
    stats = silp.record_mcap(str(out), lambda o: np.zeros(3), task=2, episodes=2, seed=12345, max_steps=3, draws=[4, 0])
    assert stats["episodes"] == 2 and stats["steps"] == 6
    _, messages = read_mcap(out)
    goals = []
    for topic, _, m in messages:
        if topic == "/scene":
            p = next(e for e in m["entities"] if e["id"] == "goal")["spheres"][0]["pose"]["position"]
            goals.append([p["x"], p["y"], p["z"]])
    env = silp.Env(task=2)
    want = [env.reset(silp.split_seed(12345, k))[12:15] for k in (4, 0)]
    np.testing.assert_allclose(goals, want, atol=1e-12)
    with out.open("rb") as f:
        meta = {m.name: dict(m.metadata) for m in make_reader(f).iter_metadata()}
    assert meta["silp.rollout"]["collision_handling"] == "store" and meta["silp.rollout"]["task"] == "task2"
    assert meta["silp.rollout"]["draws"] == "[4, 0]"
    with pytest.raises(silp.InvalidInputError, match="episodes is 3 but draws lists 2"):
        silp.record_mcap(str(tmp_path / "bad.mcap"), lambda o: np.zeros(3), task=2, episodes=3, draws=[4, 0])
