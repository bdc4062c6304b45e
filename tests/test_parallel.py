import pytest

from visgrasp_lite.parallel import map_jobs, workers


def _square_and_threads(job, threads):
    import torch

    return job * job, threads, torch.get_num_threads()


def test_jobs_in_workers_give_the_same_results_in_order_with_their_share_of_threads():
    seq = map_jobs(_square_and_threads, [1, 2, 3], threads=2, n_jobs=1)
    par = map_jobs(_square_and_threads, [1, 2, 3], threads=2, n_jobs=2)
    assert [r[0] for r in seq] == [r[0] for r in par] == [1, 4, 9]
    assert {r[1] for r in seq} == {2} and {(r[1], r[2]) for r in par} == {(1, 1)}


def test_worker_count_comes_from_the_environment(monkeypatch):
    monkeypatch.setenv("VISGRASP_JOBS", "3")
    assert workers() == 3 and workers(1) == 1
    monkeypatch.setenv("VISGRASP_JOBS", "0")
    assert workers() == 1


def _fails(job, threads):
    raise ValueError(f"job {job} failed")


def test_an_error_in_a_worker_reaches_the_caller():
    with pytest.raises(ValueError, match="job 1 failed"):
        map_jobs(_fails, [1, 2], threads=2, n_jobs=2)
