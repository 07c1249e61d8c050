"""TrainConfig's sections: one home per setting, flat names outside the code."""

from __future__ import annotations

import json

import pytest

pytest.importorskip("tyro", reason="the trainer's configuration is parsed by tyro")

import tyro  # noqa: E402

from trainer.config import CLI_STYLE, SECTION_TYPES, SETTINGS, ConfigError, TrainConfig  # noqa: E402


def test_every_setting_has_one_section_and_one_flat_name():
    attrs = [(s, f) for s, t in SECTION_TYPES.items() for f in t.__dataclass_fields__]
    assert sorted(SETTINGS.values()) == sorted(attrs)  # a bijection onto the section fields
    assert len(SETTINGS) == 70
    assert SETTINGS["algo"] == ("algo", "name") and SETTINGS["method"] == ("method", "name")
    assert set(json.loads(TrainConfig().to_json())) == set(SETTINGS)


def test_of_flat_and_replace_round_trip():
    cfg = TrainConfig.of(task=3, algo="ddpg", method="her", seed=7, hidden=(64, 32), actor_ema=(0.01,))
    assert (cfg.env.task, cfg.algo.name, cfg.method.name, cfg.run.seed) == (3, "ddpg", "her", 7)
    assert cfg.algo.hidden == (64, 32) and cfg.eval.actor_ema == (0.01,)
    assert TrainConfig.of(**cfg.flat()) == cfg
    changed = cfg.replace(seed=8)
    assert changed.run.seed == 8 and cfg.run.seed == 7
    assert {k for k, v in changed.flat().items() if cfg.flat()[k] != v} == {"seed"}
    assert TrainConfig.from_json(cfg.to_json()) == cfg
    with pytest.raises(ConfigError, match="unknown settings max_step;"):
        TrainConfig.of(max_step=10)


def test_the_command_line_names_settings_flat_and_groups_them():
    cfg = tyro.cli(TrainConfig, args=["--task", "3", "--algo", "ddpg", "--her-k", "8", "--eval-episodes", "20"], config=CLI_STYLE)
    assert (cfg.env.task, cfg.algo.name, cfg.method.her_k, cfg.eval.eval_episodes) == (3, "ddpg", 8, 20)
    assert cfg.replace(task=2, algo="sac", her_k=4, eval_episodes=100) == TrainConfig()
    with pytest.raises(SystemExit):
        tyro.cli(TrainConfig, args=["--env.task", "3"], config=CLI_STYLE)


@pytest.mark.parametrize(("name", "bad"), [("algo", "ppo"), ("task", 4), ("task", True), ("select_by", "reward"), ("gemm", "mkl")])
def test_validate_checks_every_choice_from_its_type(name, bad):
    """Configs built in code get the parser's choice check too (``CHOICES``, from the
    ``Literal`` types); ``True`` is not task 1."""
    with pytest.raises(ConfigError, match=f"unknown {name} {bad!r}; valid: "):
        TrainConfig.of(**{name: bad}).validate()
    TrainConfig.of(task=1, algo="ddpg", select_by="clean_success", validation_episodes=5, gemm="torch").validate()
