"""Shared fixtures."""

import numpy as np
import pytest

from allocator import EyeModel


@pytest.fixture(scope="session")
def model() -> EyeModel:
    return EyeModel.default()


@pytest.fixture()
def rng() -> np.random.Generator:
    return np.random.default_rng(20200410)
