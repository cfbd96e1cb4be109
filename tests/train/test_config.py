"""TrainConfig: dict round trip, typed dotted overrides, YAML recipes per agent type, clear errors."""

from __future__ import annotations

import pytest

from densetnt.commands.train import default_config_path, option_overrides
from densetnt.train.config import TrainConfig, apply_overrides, load_config
from densetnt_rt.errors import ConfigError


def test_round_trip_through_a_plain_dict():
    cfg = TrainConfig.from_dict(
        {
            "model": {"hidden_size": 32, "horizons_s": [2, 4, 6], "future_steps": 60},
            "data": {"agent_type": "cyclist", "goals": {"mode": "sparse"}},
            "epochs": 3,
        }
    )
    d = cfg.to_dict()
    assert d["model"]["horizons_s"] == [2.0, 4.0, 6.0] and d["data"]["goals"]["free_space_radius_m"] == 5.0
    assert TrainConfig.from_dict(d) == cfg


def test_dotted_overrides_are_typed():
    cfg = load_config(
        None,
        [
            "optim.lr=3e-4",
            "epochs=5",
            "data.goals.mode=sparse",
            "tensorboard=true",
            "model.horizons_s=[2, 4, 6]",
            "model.future_steps=60",
            "data.cache_dir=null",
        ],
    )
    assert cfg.optim.lr == 3e-4 and isinstance(cfg.optim.lr, float)
    assert cfg.epochs == 5 and cfg.data.goals.mode == "sparse" and cfg.tensorboard is True
    assert cfg.model.horizon_steps == (19, 39, 59) and cfg.data.cache_dir is None


@pytest.mark.parametrize(
    "override, words",
    [
        ("optim.lrr=1", "lrr"),
        ("epochs=abc", "epochs"),
        ("epochs=2.5", "epochs"),
        ("data.goals.mode=grid", "mode"),
        ("noequals", "KEY=VALUE"),
        ("data.agent_type=truck", "agent_type"),
    ],
)
def test_bad_overrides_name_the_key(override, words):
    with pytest.raises(ConfigError, match=words):
        load_config(None, [override])


def test_recipes_follow_the_paper_and_the_agent_type():
    for agent in ("vehicle", "pedestrian", "cyclist"):
        cfg = load_config(default_config_path(agent))
        assert cfg.data.agent_type == agent
        assert (cfg.batch_size, cfg.epochs, cfg.model.hidden_size) == (64, 16, 128)
        assert (cfg.optim.lr, cfg.optim.lr_step_epochs, cfg.optim.lr_gamma) == (1e-3, 5, 0.3)
    ped = load_config(default_config_path("pedestrian"))
    assert ped.data.goals.include_crosswalks and ped.data.goals.free_space_radius_m == 15.0


def test_override_does_not_mutate_its_input():
    d = {"optim": {"lr": 1.0}}
    assert apply_overrides(d, ["optim.lr=2"])["optim"]["lr"] == 2 and d["optim"]["lr"] == 1.0


def test_cli_options_become_overrides():
    o = option_overrides(agent_type="pedestrian", epochs=3, lr=None, synth=True, tensorboard=None)
    assert o == ["data.agent_type=pedestrian", "epochs=3", "data.source=synth"]


def test_per_rank_batch_splits_the_global_batch():
    cfg = TrainConfig(batch_size=64, micro_batch_size=16)
    assert cfg.per_rank_batch(1) == (16, 4) and cfg.per_rank_batch(2) == (16, 2)
    assert TrainConfig(batch_size=6).per_rank_batch(4) == (2, 1)


def test_a_scene_encoder_needs_polyline_frames_and_radii_need_a_scene_encoder():
    with pytest.raises(ConfigError, match="data.vectoriser.frame=polyline"):
        load_config(None, ["model.encoder=scene"])
    with pytest.raises(ConfigError, match="data.vectoriser.frame=target"):
        load_config(None, ["data.vectoriser.frame=polyline"])
    with pytest.raises(ConfigError, match="belong to encoder=scene"):
        load_config(None, ["model.goal_radius_m=25"])
    cfg = load_config(None, ["model.encoder=scene", "data.vectoriser.frame=polyline", "model.goal_radius_m=25"])
    assert cfg.model.element_size == cfg.model.hidden_size + 4
