"""torchpi2.study: the task specs render the keys and labels the results files hold."""

import pytest

from torchpi2.defaults import case, table
from torchpi2.study import tuning
from torchpi2.study.spec import TaskSpec


def test_a_spec_renders_the_keys_and_labels_of_the_files():
    arm = TaskSpec("arm", 10)
    assert (arm.key, arm.label, str(arm)) == ("arm:10", "arm_10", "arm:10")
    assert (TaskSpec("reach").key, TaskSpec("reach").label) == ("reach", "reach")
    assert TaskSpec.parse("arm:10") == arm and TaskSpec.parse("reach") == TaskSpec("reach")
    assert case("arm", 10) == "arm:10" and case("arm", 10, 0.1) == "arm:10 noise 0.1"
    assert (
        tuning.label("arm", 10, 1.0) == "arm_10_noise_1" and tuning.label("reach", None) == "reach"
    )


def test_every_settings_case_parses_back_to_itself():
    for key in table():
        spec = TaskSpec.parse(key.partition(" noise ")[0])
        assert key.startswith(spec.key) and (spec.dof is None) == (spec.name != "arm"), key


@pytest.mark.parametrize("key", ["arm:", "arm:0", "arm:x", ":10", "arm:-2"])
def test_a_bad_key_is_a_clear_error(key):
    with pytest.raises(ValueError, match="NAME or NAME:DOF with DOF a positive integer"):
        TaskSpec.parse(key)


def test_a_spec_builds_its_task():
    assert TaskSpec("arm", 10).build().dmp.dof == 10
    assert TaskSpec("reach").build().dmp.dof == 1
