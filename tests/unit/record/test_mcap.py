"""troop.record.mcap: run.mcap written in-process through the recorder lifecycle, read back with
the tests' own MCAP reader (`support.mcap_log`, not `pipelines.read`)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from support.mcap_log import log_time, read_log, stamp_ns
from support.runs import Interrupt, Run, composed, record

from troop.log_contract import COSTS, GOALS, LOG_FILE, OBSTACLE_MAP, OBSTACLES, POSES, TERMS
from troop.record.mcap.recorder import McapRecorder


@pytest.fixture(scope="module")
def listed(tmp_path_factory: pytest.TempPathFactory) -> Run:
    """30 steps of two_groups, the cost vectors of vehicles 2 and 0 only."""
    config, resolved = composed(
        "seed=1",
        "scenario.max_steps=30",
        "record.costs.vehicles=listed",
        "record.costs.listed=[2,0]",
    )
    return record(config, resolved, tmp_path_factory.mktemp("mcap"), mcap=True)


def test_the_log_holds_every_pose_and_the_listed_vehicles_costs(listed: Run) -> None:
    assert listed.folder is not None
    log = read_log(listed.folder / LOG_FILE)
    assert set(log.messages) == {POSES, COSTS, OBSTACLE_MAP, GOALS, OBSTACLES}
    np.testing.assert_array_equal(log.positions(), listed.kept.positions)
    turn = log.headings() - np.array([s.headings for s in listed.kept.steps])
    np.testing.assert_allclose(np.angle(np.exp(1j * turn)), 0.0, atol=1e-12)  # modulo 2 pi
    assert len(log.poses) == 31 and len(log.costs) == 30
    for k, message in enumerate(log.poses):
        assert message.log_time == message.publish_time == log_time(k, listed.scenario.dt)
        assert stamp_ns(message.decoded.timestamp) == message.log_time
        assert message.sequence == k
    assert [m.decoded.step for m in log.costs] == list(range(30))
    assert all([v.vehicle for v in m.decoded.vehicles] == [0, 2] for m in log.costs)
    for term in TERMS:
        expected = [getattr(c, term)[[0, 2]] for c in listed.kept.costs]
        np.testing.assert_array_equal(log.term(term), np.array(expected, dtype=np.float32))
    chosen = [[v.chosen for v in m.decoded.vehicles] for m in log.costs]
    assert chosen == [c.chosen[[0, 2]].tolist() for c in listed.kept.costs]
    assert log.world["cost_vehicles"] == [0, 2]
    assert log.world["n_vehicles"] == 4
    assert log.config == listed.header.config
    assert log.status == {"status": "complete", "steps": 30, "reason": "max_steps"}


def test_ctrl_c_finishes_the_log_marked_incomplete(tmp_path: Path) -> None:
    config, resolved = composed("seed=3", "scenario.max_steps=60")
    with pytest.raises(KeyboardInterrupt):
        record(config, resolved, tmp_path, mcap=True, also=[Interrupt(at=17)])
    log = read_log(tmp_path / LOG_FILE)
    assert log.summary is not None  # finished: summary and footer written
    assert log.status == {"status": "incomplete", "steps": 17, "reason": "KeyboardInterrupt"}
    # the log is started last and fed last: it has poses 0..16, cut before pose 17
    assert [m.decoded.step for m in log.costs] == list(range(17))
    assert len(log.poses) == 17


def test_a_start_that_fails_leaves_no_half_written_log(listed: Run, tmp_path: Path) -> None:
    path = tmp_path / LOG_FILE
    broken = dataclasses.replace(listed.header, config={"seed": {1, 2}})  # not JSON: a set
    recorder = McapRecorder(path)
    with pytest.raises(TypeError, match="not JSON serializable"):
        recorder.start(broken)
    assert not path.exists()
