import pytest

# short launches: t_F = 50 s in 10 control intervals of 5 s
SHORT = {"overrides": {"launch.t_final_s": 50.0}, "control_interval_s": 5.0}


@pytest.fixture
def short_kwargs():
    return {"overrides": dict(SHORT["overrides"]), "control_interval_s": SHORT["control_interval_s"]}


@pytest.fixture(autouse=True)
def _torch_threads_restored():
    """The evaluating commands set torch to one thread for the whole process (use_one_torch_thread):
    give every later test the thread count it would have had."""
    import sys

    torch = sys.modules.get("torch")
    before = torch.get_num_threads() if torch else None
    yield
    torch = sys.modules.get("torch")
    if torch is not None and before is not None:
        torch.set_num_threads(before)
