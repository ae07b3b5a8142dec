"""Fixtures for the pose tests: the real weights, fetched once per session (cached on disk)."""

from __future__ import annotations

import pytest

from vgpn_bt.perception.models import FetchedModel, fetch_model


@pytest.fixture(scope="session")
def pose_model() -> FetchedModel:
    """The converted model in the models directory; downloads it on the first run only."""
    return fetch_model()


@pytest.fixture(scope="session")
def pose_estimator(pose_model):
    """One OpenPoseEstimator (default settings) shared by the tests."""
    from vgpn_bt.perception.estimator import OpenPoseEstimator

    return OpenPoseEstimator(pose_model.path)
