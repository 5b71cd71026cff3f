"""baselines.learned_agents: which shipped agent was trained on which env."""

from pathlib import Path

import pytest
import yaml

from baselines import cameras_table
from baselines.learned_agents import (
    PRETRAINED,
    ShippedAgent,
    agents_for,
    read_agent,
    shipped_agents,
    trained_on,
)

FW = "uav_chase_env/FixedWingChase-v0"


def _agent(settings, env=FW, name="a"):
    return ShippedAgent(Path(name), env, tuple(settings))


def _write(tmp_path, name, cfg, model=True):
    d = tmp_path / name
    d.mkdir()
    (d / "config.yml").write_text(yaml.safe_dump(cfg))
    if model:
        (d / "model.zip").write_bytes(b"")
    return d


def test_an_agent_is_trained_on_the_cells_of_its_settings_only():
    gimbal = _agent([{"camera": "gimbal"}])
    assert trained_on(gimbal, "FixedWingChase-v0", {"camera": "gimbal", "occlusion": False})
    assert not trained_on(gimbal, "FixedWingChase-v0", {"camera": "gimbal", "occlusion": True})
    assert not trained_on(gimbal, "FixedWingChase-v0", {"camera": "nadir", "occlusion": False})
    assert not trained_on(gimbal, "HoverChase-v0", {"camera": "gimbal"})  # another env id
    nadir = _agent([{}, {"delay": 1.0}])
    assert trained_on(nadir, FW, {"camera": "nadir", "occlusion": False})  # explicit defaults
    assert not trained_on(_agent([{"delay": 1.0}]), FW, {})  # a delayed sensor is another env


def test_reward_weights_and_lost_time_do_not_change_the_env_an_agent_acts_in():
    agent = _agent([{"camera": "gimbal", "occlusion": True, "lost_time": 10.0,
                     "reward_weights": {"fov_cost": 1.0}, "backend": "numpy"}])
    assert trained_on(agent, FW, {"camera": "gimbal", "occlusion": True})
    assert not trained_on(agent, FW, {"camera": "gimbal", "occlusion": True, "max_range": 100.0})


def test_read_agent_merges_the_env_mix_into_the_env_kwargs(tmp_path):
    d = _write(tmp_path, "x", {"env": FW, "env_kwargs": {"camera": "gimbal"},
                               "hyperparams": {"env_mix": [{}, {"occlusion": True}]}})
    agent = read_agent(d)
    assert agent.name == "x" and agent.env_id == FW
    assert agent.settings == ({"camera": "gimbal"}, {"camera": "gimbal", "occlusion": True})
    assert agents_for("FixedWingChase-v0", {"camera": "gimbal", "occlusion": True}, [agent]) == [agent]


@pytest.mark.parametrize("cfg,match", [
    ({"env": "Nope-v0"}, "env must be one of"),
    ("- just a list", "env must be one of"),
    ({"env": FW, "hyperparams": {"env_mix": {"delay": 1}}}, "env_mix"),
])
def test_a_bad_config_is_a_value_error_naming_the_file(tmp_path, cfg, match):
    d = tmp_path / "bad"
    d.mkdir()
    (d / "config.yml").write_text(cfg if isinstance(cfg, str) else yaml.safe_dump(cfg))
    with pytest.raises(ValueError, match=match) as e:
        read_agent(d)
    assert "config.yml" in str(e.value)
    with pytest.raises(ValueError, match="cannot read"):
        read_agent(tmp_path / "missing")


def test_shipped_agents_lists_folders_with_a_model_only(tmp_path):
    _write(tmp_path, "b", {"env": FW})
    _write(tmp_path, "a", {"env": FW})
    _write(tmp_path, "no_model", {"env": FW}, model=False)
    assert [a.name for a in shipped_agents(tmp_path)] == ["a", "b"]
    assert shipped_agents(tmp_path / "missing") == []


def test_the_shipped_agents_are_found_in_their_cells():
    names = {a.name: a for a in shipped_agents(PRETRAINED)}
    assert {"HoverChase-v0", "FixedWingChase-v0", "FixedWingChase-v0-gimbal"} <= set(names)
    for name in ("FixedWingChase-v0", "FixedWingChase-v0-residual-standoff"):
        assert trained_on(names[name], FW, {})
        assert not trained_on(names[name], FW, {"camera": "gimbal"})
    assert trained_on(names["HoverChase-v0"], "HoverChase-v0", {})  # its reward weights aside
    gimbal = names["FixedWingChase-v0-gimbal"]
    assert [(c, o) for c in cameras_table.CAMERAS for o in cameras_table.OCCLUSION
            if trained_on(gimbal, FW, {"camera": c, "occlusion": o})] == [("gimbal", False)]


def test_the_study_evaluates_each_agent_in_its_cells_only(monkeypatch):
    calls = {}

    def fake(env, names, episodes, seed, kwargs, progress=False):
        calls[(kwargs["camera"], kwargs["occlusion"])] = names
        return {"policies": {n: {} for n in names}}

    monkeypatch.setattr(cameras_table, "evaluate_policies", fake)
    agents = [_agent([{"camera": "gimbal", "occlusion": True}], name="/x/occ"), _agent([{}], name="/x/nadir")]
    study = cameras_table.run_study("FixedWingChase-v0", 1, 0, agents=agents)
    classical = list(cameras_table.CHASERS["FixedWingChase-v0"])
    assert calls[("gimbal", True)] == classical + ["/x/occ"]
    assert calls[("nadir", False)] == classical + ["/x/nadir"]
    assert all(v == classical for k, v in calls.items() if k not in {("gimbal", True), ("nadir", False)})
    learned = {(c["camera"], c["occlusion"]): c["learned"] for c in study["cells"]}
    assert learned[("gimbal", True)] == ["learned:occ"] and learned[("body", False)] == []
    assert study["policies"] == classical
    assert study["agents"] == {"learned:occ": "/x/occ", "learned:nadir": "/x/nadir"}
