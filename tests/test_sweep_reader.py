"""The measured DMA temperature-sweep reader (format smpvisco-dma-sweep/1)."""

import numpy as np
import pytest

from smpvisco.core.errors import InputError
from smpvisco.identification.formats.temperature_sweep import read_temperature_sweep

HEADER = "# format: smpvisco-dma-sweep/1\n# frequency [Hz]: 1\n"


def write(tmp_path, text, name="sweep.csv"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_units_are_converted(tmp_path):
    path = write(
        tmp_path,
        HEADER + "temperature [K],storage_modulus [GPa],loss_modulus [kPa],tan_delta [-]\n"
        "313.15,0.5,2000,0.004\n373.15,0.1,5000,0.05\n",
    )
    frame = read_temperature_sweep(path)
    np.testing.assert_allclose(frame["temperature_C"], [40.0, 100.0], atol=1e-12)
    np.testing.assert_allclose(frame["storage_MPa"], [500.0, 100.0])
    np.testing.assert_allclose(frame["loss_MPa"], [2.0, 5.0])
    np.testing.assert_allclose(frame["tan_delta"], [0.004, 0.05])


def test_shipped_sweep_reads(tmp_path):
    frame = read_temperature_sweep("data/raw/virtual_nafion/temperature_sweep.csv")
    assert frame["temperature_C"].is_monotonic_increasing and len(frame) > 300
    assert (frame["storage_MPa"] > 0).all()


@pytest.mark.parametrize(
    ("body", "where"),
    [
        (
            "temperature [degC],storage_modulus [MPa],tan_delta [-]\n40,1,0.1\n",
            "column 'loss_modulus'",
        ),
        (
            "temperature [degC],storage_modulus [MPa],loss_modulus [MPa],tan_delta [-]\n"
            "40,100,1,0.01\n39,90,1,0.011\n",
            "row 5",
        ),
        (
            "temperature [degC],storage_modulus [MPa],loss_modulus [MPa],tan_delta [-]\n"
            "40,100,1,0.01\n41,-1,1,0.011\n",
            "row 5",
        ),
        (
            "temperature [degC],storage_modulus [psi],loss_modulus [MPa],tan_delta [-]\n"
            "40,100,1,0.01\n",
            "column 'storage_modulus'",
        ),
        (
            "temperature [degC],storage_modulus [MPa],loss_modulus [MPa],tan_delta [-]\n"
            "40,abc,1,0.01\n",
            "row 4",
        ),
    ],
)
def test_bad_sweeps_name_file_and_place(tmp_path, body, where):
    path = write(tmp_path, HEADER + body)
    with pytest.raises(InputError) as info:
        read_temperature_sweep(path)
    assert str(info.value).startswith(f"{path}:{where}")
