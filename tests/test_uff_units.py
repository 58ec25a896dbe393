"""UFF dataset 164 (units) in the one UFF58 reader: every record comes back in SI.

The file values are made from SI ones by the physics of the units (a displacement in mm is 1000× the
one in m, a moment in N·mm 1000× the one in N·m, a pressure in mN/mm² …), not by the reader's exponent
rule, and what is read back is compared with the SI quantities.
"""
from __future__ import annotations

import numpy as np
import pytest

from components.errors import InputError
from components.formats.ntf import read_ntf_uff58
from components.formats.spectra import read_spectra
from components.formats.tables import read_uff58
from components.formats.uff import read_records

pyuff = pytest.importorskip("pyuff")

F_HZ = np.array([20.0, 80.0, 250.0, 600.0])
NODE = 7
IFACE = [{"name": "mount", "ref_point": [0.0, 0.0, 0.0]}]
# directions written with a negative sign (data negated), to see |dir| used for the dimension
NEG_RSP, NEG_REF = {2, 5}, {1, 6}


def _units(length, force, temp=1.0, offset=0.0):
    return pyuff.prepare_164(units_code=9, units_description="test units", temp_mode=1, length=float(length),
                             force=float(force), temp=float(temp), temp_offset=float(offset))


def _write(path, records, units=()):
    pyuff.UFF(str(path)).write_sets(list(units) + list(records), mode="add")
    return path


def _passive_D(seed=3):
    """A random symmetric passive 6×6 D(ω) = S (K − ω² M + iωC) S [N/m, N/rad, N·m/rad], S scaling the
    translational and rotational DOFs (K, M, C symmetric positive definite)."""
    rng = np.random.default_rng(seed)

    def spd(scale):
        a = rng.standard_normal((6, 6))
        return scale * (a @ a.T + 6 * np.eye(6))

    K, M, C = spd(1.0), spd(1e-6), spd(1e-4)
    S = np.diag([1e3, 1e3, 1e3, 1e2, 1e2, 1e2])
    w = 2 * np.pi * F_HZ
    D = np.array([S @ (K - wk**2 * M + 1j * wk * C) @ S for wk in w])
    assert np.allclose(D, np.swapaxes(D, 1, 2))
    assert all(np.linalg.eigvalsh(Dk.imag).min() > 0 for Dk in D)  # passive: Im D positive definite
    return D


def _file_scale(i, j, length, force):
    """Factor from the SI value of response DOF i per reference DOF j to its value in the file's units:
    u [m] → mm ×Lf, θ [rad] unchanged; per force: F [N] → F·Ff, per moment: M [N·m] → M·Ff·Lf."""
    rsp = length if i < 3 else 1.0
    ref = force if j < 3 else force * length
    return rsp / ref


def _frf_records(H_si, length, force, kind=8, exponents=False):
    """UFF58 records of a 6×6 receptance (kind 8) or accelerance (kind 12) matrix in the file's units."""
    w = 2 * np.pi * F_HZ
    to_kind = {8: np.ones_like(w), 12: -(w**2)}[kind]
    recs = []
    for i in range(6):
        for j in range(6):
            sign = (-1 if i + 1 in NEG_RSP else 1) * (-1 if j + 1 in NEG_REF else 1)
            data = sign * H_si[:, i, j] * to_kind * _file_scale(i, j, length, force)
            ex = {}
            if exponents:
                ex = dict(ordinate_len_unit_exp=1 if i < 3 else 0, ordinate_force_unit_exp=0,
                          orddenom_len_unit_exp=0 if j < 3 else 1, orddenom_force_unit_exp=1)
            recs.append(pyuff.prepare_58(
                binary=1, func_type=4, rsp_node=NODE, rsp_dir=(-1 if i + 1 in NEG_RSP else 1) * (i + 1),
                ref_node=NODE, ref_dir=(-1 if j + 1 in NEG_REF else 1) * (j + 1), data=data.astype(complex),
                x=F_HZ, id1=f"H{i + 1}_{j + 1}", ordinate_spec_data_type=kind, abscissa_spec_data_type=18,
                orddenom_spec_data_type=13, **ex))
    return recs


def _rel_err(D, D_ref):
    """Largest entry error, each entry relative to its natural scale sqrt(|D_ii D_jj|)."""
    d = np.abs(np.diagonal(D_ref, axis1=1, axis2=2))
    return float((np.abs(D - D_ref) / np.sqrt(d[:, :, None] * d[:, None, :])).max())


@pytest.fixture(scope="module")
def frf():
    D = _passive_D()
    return D, np.linalg.inv(D)


def test_receptance_si_without_units_record(frf, tmp_path):
    D, H = frf
    path = _write(tmp_path / "si.uff", _frf_records(H, 1.0, 1.0))
    tab = read_uff58(path, "m", IFACE, [NODE])
    assert np.array_equal(tab.f_table, F_HZ)
    assert _rel_err(tab.D_table, D) < 1e-12


@pytest.mark.parametrize("exponents", [True, False], ids=["exponents", "inferred"])
@pytest.mark.parametrize("length,force", [(1000.0, 1.0), (1000.0, 1000.0), (1.0, 1000.0)],
                         ids=["mm_N", "mm_mN", "m_mN"])
def test_receptance_in_file_units(frf, tmp_path, length, force, exponents):
    """mm (and mN): translational and rotational terms and the mixed cross terms (u per moment 1/N,
    rotation per force rad/N) all back to SI; the frequency axis is not touched."""
    D, H = frf
    path = _write(tmp_path / "mm.uff", _frf_records(H, length, force, exponents=exponents), [_units(length, force)])
    raw = {s["id1"].strip(): s["data"] for s in pyuff.UFF(str(path)).read_sets() if s["type"] == 58}
    assert np.allclose(raw["H1_1"] / H[:, 0, 0], -length / force)  # the file really is in its units (dir -1)
    assert np.allclose(raw["H4_4"] / H[:, 3, 3], 1.0 / (force * length))
    tab = read_uff58(path, "m", IFACE, [NODE])
    assert np.array_equal(tab.f_table, F_HZ)
    assert _rel_err(tab.D_table, D) < 1e-12
    by_id = {s["id1"].strip(): s for s in read_records(path)}
    for i, j in ((0, 0), (0, 3), (3, 0), (3, 3)):  # receptance entries themselves, signs from the directions
        sign = (-1 if i + 1 in NEG_RSP else 1) * (-1 if j + 1 in NEG_REF else 1)
        assert np.allclose(sign * by_id[f"H{i + 1}_{j + 1}"]["data"], H[:, i, j], rtol=1e-13, atol=0)


def test_accelerance_mm_per_s2_per_newton(frf, tmp_path):
    D, H = frf
    path = _write(tmp_path / "acc.uff", _frf_records(H, 1000.0, 1.0, kind=12), [_units(1000.0, 1.0)])
    tab = read_uff58(path, "m", IFACE, [NODE])
    assert _rel_err(tab.D_table, D) < 1e-12


def _ntf_records(H_si, length, force, exponents=False):
    """NTF records p/F (Pa/N) and p/M (Pa/(N·m)) in the file's units: p [Pa] → p·Ff/Lf² (force per area),
    F → F·Ff, M → M·Ff·Lf."""
    recs = []
    for t in range(H_si.shape[1]):
        for j in range(H_si.shape[2]):
            d = j % 6 + 1
            sign = -1 if d in NEG_REF else 1
            per = force if d <= 3 else force * length
            data = sign * H_si[:, t, j] * (force / length**2) / per
            ex = {}
            if exponents:
                ex = dict(ordinate_len_unit_exp=-2, ordinate_force_unit_exp=1,
                          orddenom_len_unit_exp=0 if d <= 3 else 1, orddenom_force_unit_exp=1)
            recs.append(pyuff.prepare_58(
                binary=1, func_type=4, rsp_node=1 + t, rsp_dir=t, ref_node=100 + j // 6, ref_dir=sign * d,
                data=data.astype(complex), x=F_HZ, id1=f"p{t}/{j}", ordinate_spec_data_type=15,
                abscissa_spec_data_type=18, orddenom_spec_data_type=13, **ex))
    return recs


@pytest.mark.parametrize("exponents", [True, False], ids=["exponents", "inferred"])
@pytest.mark.parametrize("length,force", [(1.0, 1000.0), (1000.0, 1000.0), (1000.0, 1.0)],
                         ids=["m_mN", "mm_mN", "mm_N"])
def test_ntf_pressure_per_force_in_file_units(tmp_path, length, force, exponents):
    rng = np.random.default_rng(5)
    H = rng.standard_normal((len(F_HZ), 2, 12)) + 1j * rng.standard_normal((len(F_HZ), 2, 12))
    H[:, :, 3:6] *= 0.1  # Pa/(N·m)
    path = _write(tmp_path / "ntf.uff", _ntf_records(H, length, force, exponents), [_units(length, force)])
    ntf = read_ntf_uff58(path, {"m1": 100, "m2": 101}, {"ear": 1, "rear": 2})
    assert np.array_equal(ntf.f_hz, F_HZ)
    assert np.allclose(ntf.H, H, rtol=1e-13, atol=0)


def test_spectrum_without_denominator(tmp_path):
    """A spectrum (no denominator, type 0 in record 10) of an acceleration in mm/s²: m/s²."""
    a = np.array([1.0 + 2.0j, -3.0j, 0.5, 4.0 - 1.0j])
    rec = pyuff.prepare_58(binary=1, func_type=1, rsp_node=3, rsp_dir=2, ref_node=0, ref_dir=0, id1="acc_y",
                           x=F_HZ, data=a * 1000.0, ordinate_spec_data_type=12, abscissa_spec_data_type=18,
                           orddenom_spec_data_type=0)
    path = _write(tmp_path / "spec.uff", [rec], [_units(1000.0, 1.0)])
    f, out = read_spectra(path, ["acc_y"])
    assert np.array_equal(f, F_HZ) and np.allclose(out["acc_y"], a, rtol=1e-14, atol=0)


def _general(**kw):
    args = dict(binary=1, func_type=4, rsp_node=1, rsp_dir=1, ref_node=1, ref_dir=1, id1="odd_one", x=F_HZ,
                data=np.ones(len(F_HZ), complex), ordinate_spec_data_type=1, abscissa_spec_data_type=18,
                orddenom_spec_data_type=13)
    args.update(kw)
    return pyuff.prepare_58(**args)


def test_si_units_record_changes_nothing(tmp_path):
    """A 164 record with SI factors (given twice, equal): any record as it is, a general one too."""
    path = _write(tmp_path / "si164.uff", [_general()], [_units(1.0, 1.0), _units(1.0, 1.0)])
    assert np.array_equal(read_records(path)[0]["data"], np.ones(len(F_HZ)))


def test_refusals_name_the_file(tmp_path):
    mm = [_units(1000.0, 1.0)]
    cases = {
        "general.uff": ([_general()], mm, r"'odd_one'.*cannot be converted.*general"),
        "two164.uff": ([_general(ordinate_spec_data_type=8)], [_units(1000.0, 1.0), _units(1.0, 1.0)],
                       "different factors"),
        "zero.uff": ([_general(ordinate_spec_data_type=8)], [_units(0.0, 1.0)], "length factor 0.0"),
        "psd.uff": ([_general(func_type=9, ordinate_spec_data_type=12, orddenom_spec_data_type=0)], mm,
                    "function type 9"),
        "contradict.uff": ([_general(ordinate_spec_data_type=8, ordinate_len_unit_exp=2)], mm,
                           "exponents give the ordinate L\\^2"),
        "offset.uff": ([_general(ordinate_temp_unit_exp=1)], [_units(1.0, 1.0, 1.8, 459.67)], "affine"),
        "scalar.uff": ([_general(ordinate_spec_data_type=8, rsp_dir=0)], mm, "direction 0"),
    }
    for name, (recs, units, why) in cases.items():
        path = _write(tmp_path / name, recs, units)
        with pytest.raises(InputError, match=why) as err:
            read_records(path)
        assert str(path) in str(err.value), name
    # through a caller, too
    with pytest.raises(InputError, match="general.uff"):
        read_uff58(tmp_path / "general.uff", "m", IFACE, [1])
