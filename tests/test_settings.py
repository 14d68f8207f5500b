"""One settings pattern for every agent settings class: fields declared once, checked by one
mechanism, errors naming Class.field, a table for the docs; the student's settings typed."""

from __future__ import annotations

import dataclasses

import pytest

from skygrip_agents import ExpertSettings, MissionSettings, Settings, settings_table
from skygrip_agents.control import MPPIConfigError, MPPICost, MPPISettings
from skygrip_agents.expert import FSMConfig, FSMConfigError
from skygrip_agents.learning import DaggerSettings, FitSettings, PolicyInputs
from skygrip_agents.learning.student import StudentSettings, StudentTraining
from skygrip_agents.perception import ClassicalDetectorSettings, LocalizerSettings, TrackerSettings
from skygrip_env import ConfigError

CLASSES = [ExpertSettings, MPPISettings, MPPICost, FSMConfig, MissionSettings, ClassicalDetectorSettings,
           LocalizerSettings, TrackerSettings, PolicyInputs, FitSettings, DaggerSettings, StudentSettings,
           StudentTraining]


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.__name__)
def test_every_field_is_declared_once_and_tabled(cls):
    assert issubclass(cls, Settings) and dataclasses.is_dataclass(cls)
    defaults = cls()  # the defaults pass their own checks
    table = settings_table(cls)
    for f in dataclasses.fields(cls):
        assert f"`{f.name}`" in table, f.name
        assert f.metadata["skygrip_setting"][1], f"{cls.__name__}.{f.name} has no meaning"
    assert table.count("\n") == len(dataclasses.fields(cls)) + 1
    assert cls.from_mapping({}) == defaults
    with pytest.raises(dataclasses.FrozenInstanceError):
        setattr(defaults, dataclasses.fields(cls)[0].name, None)


@pytest.mark.parametrize("cls, field, bad, error", [
    (ExpertSettings, "standoff", 0.5, ConfigError),
    (ExpertSettings, "solve_every", 1.5, ConfigError),
    (ExpertSettings, "perception", "sonar", ConfigError),
    (ExpertSettings, "barrier_wind", (0.7, 0.35), ConfigError),
    (ExpertSettings, "mppi", "fast", ConfigError),
    (MPPISettings, "horizon", 0, MPPIConfigError),
    (MPPICost, "tilt", -1.0, MPPIConfigError),
    (FSMConfig, "hold_tol", 0.0, FSMConfigError),
    (MissionSettings, "cruise_speed", "1", ConfigError),
    (TrackerSettings, "selection", "farthest", ConfigError),
    (PolicyInputs, "obs_frame", "body", ConfigError),
    (FitSettings, "hidden", (), ConfigError),
    (StudentSettings, "track_check", "yes", ConfigError),
    (StudentTraining, "near_weight", -1.0, ConfigError),
])
def test_a_bad_value_names_the_class_the_field_and_what_is_allowed(cls, field, bad, error):
    with pytest.raises(error) as err:
        cls(**{field: bad})
    assert f"{cls.__name__}.{field}" in str(err.value)


def test_rules_between_fields_are_checked_too():
    with pytest.raises(FSMConfigError, match="hold_tol <= hold_exit_tol"):
        FSMConfig(hold_tol=0.06)
    with pytest.raises(MPPIConfigError, match=r"MPPISettings.control_high\[0\]"):
        MPPISettings(control_low=(0.5, -1, -1, -1), control_high=(0.0, 1, 1, 1))
    with pytest.raises(ConfigError, match="scan=True needs track=True"):
        StudentTraining(scan=True, track=False)


def test_unknown_names_are_refused_with_a_hint():
    with pytest.raises(ConfigError, match=r"unknown ExpertSettings field\(s\) 'standof' \(did you mean 'standoff'\?\)"):
        ExpertSettings.from_mapping({"standof": 0.05})
    assert ExpertSettings.from_mapping({"standoff": 0.05}).standoff == 0.05


def test_a_students_record_loads_typed_old_and_new():
    """policy.pt records carry the student's settings as plain keys; a record without them (an older
    file) takes the defaults, and other keys (the network's shape, the training log) are ignored."""
    assert StudentSettings.of({"obs_dim": 26, "round_log": []}) == StudentSettings()
    loaded = StudentSettings.of({"track_gain": 0.3, "track_check": True, "clearance_reflex": 0.01})
    assert (loaded.track_gain, loaded.track_check, loaded.clearance_reflex) == (0.3, True, 0.01)
    assert StudentTraining().fit_options()["target_noise"] == [0.005, 0.02]  # YAML-ready
