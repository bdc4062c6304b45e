from visgrasp_lite.parallel import pool_map, workers


def _square(x):
    return x * x


def test_pool_map_gives_the_same_results_in_order_in_workers():
    assert pool_map(_square, [1, 2, 3], 1) == pool_map(_square, [1, 2, 3], 2) == [1, 4, 9]


def test_worker_count_comes_from_the_environment(monkeypatch):
    monkeypatch.delenv("VISGRASP_WORKERS", raising=False)
    monkeypatch.setenv("VISGRASP_JOBS", "3")
    assert workers() == 3 and workers(1) == 1
    monkeypatch.setenv("VISGRASP_WORKERS", "2")
    assert workers() == 2
    monkeypatch.setenv("VISGRASP_WORKERS", "0")
    monkeypatch.setenv("VISGRASP_JOBS", "0")
    assert workers() == 1
