"""Brake roughness-noise laws and analyses (components.brake, uci brake): thesis ch. 2–3."""
import subprocess
import sys

import numpy as np
import pytest

from components import brake
from components.formats.spectra import read_spectra
from components.errors import InputError


def test_eq32_thesis_number_and_limits():
    """γ = 0.10 from 2.5 to 5 bar: +2.1 dB; γ → 0 and γ → ∞ reduce to P^(2/3) and P (Eq 3.1)."""
    assert abs(brake.combined_level_change(5.0, 2.5, 0.10) - 2.1) < 0.05
    P = np.linspace(1.0, 10.0, 10)
    assert np.allclose(brake.combined_level_change(P, 2.5, 0.0), brake.contact_level_change(P, 2.5, "normal"), atol=1e-12)
    assert np.allclose(brake.combined_level_change(P, 2.5, 1e12), brake.contact_level_change(P, 2.5, "tangential"),
                       atol=1e-3)
    assert np.isclose(brake.contact_level_change(5.0, 2.5, "normal"), 10 * (2 / 3) * np.log10(2))  # 2.0 dB/doubling
    assert np.isclose(brake.contact_level_change(5.0, 2.5, "tangential"), 10 * np.log10(2))  # 3 dB per doubling


def test_roughness_and_speed_laws():
    assert np.isclose(brake.roughness_level_change(2.0, 1.0, 0.8), 20 * 0.8 * np.log10(2))
    assert np.isclose(brake.speed_level_change(2.9, 1.3, 1.0), 20 * np.log10(2.9 / 1.3))
    both = brake.roughness_speed_level_change(2.0, 1.0, 3.0, 1.5, n=0.9, m=1.1)
    assert np.isclose(both, brake.speed_level_change(2.0, 1.0, 0.9) + brake.roughness_level_change(3.0, 1.5, 1.1))
    lo, hi = brake.speed_limits(np.array([1.3, 2.6]), 1.3, "eq2.3")
    assert np.allclose(lo, [0.0, 20 * 0.7 * np.log10(2)]) and np.allclose(hi, [0.0, 20 * 0.96 * np.log10(2)])
    assert brake.N_RANGES["eq2.2"] == (0.6, 1.1) and brake.M_RANGES["eq2.3"] == (0.8, 1.16)


def test_gamma_eq33_on_synthetic_frfs():
    f = np.linspace(50.0, 1200.0, 2301)
    Hn = 1.0 / (1.0 - (f / 400.0) ** 2 + 0.05j * f / 400.0)
    assert np.isclose(brake.gamma_from_frf(f, 0.1 * Hn * np.exp(1j * f), Hn), 0.1, rtol=1e-12)  # phase is irrelevant
    Ht = np.where(f < 550.0, 0.0, 1.0)  # |Ht|² = 1 on 550–1000 Hz, |Hn|² = 1 on 100–1000 Hz → γ = sqrt(0.5)
    assert abs(brake.gamma_from_frf(f, Ht, np.ones_like(f)) - np.sqrt(0.5)) < 2e-3


def test_eq34_on_synthetic_uncorrelated_inputs():
    """Three uncorrelated random accelerations through known filters: Eq 3.4 from their spectra
    matches the spectrum of the summed pressure; with correlated inputs it does not."""
    from scipy import signal

    rng = np.random.default_rng(1)
    fs, n = 4096.0, 2**18
    filters = [signal.butter(2, [b0, b1], "bandpass", fs=fs) for b0, b1 in ((100, 400), (200, 700), (300, 1000))]
    gains = (0.5, 1.0, 2.0)

    def run(acc):
        p = sum(g * signal.lfilter(b, a, x) for (b, a), g, x in zip(filters, gains, acc))
        f, Pp = signal.welch(p, fs, nperseg=4096)
        Pa = [signal.welch(x, fs, nperseg=4096)[1] for x in acc]
        H = [g * signal.freqz(b, a, worN=f, fs=fs)[1] for (b, a), g in zip(filters, gains)]
        est = brake.interior_pressure_estimate(np.sqrt(Pa), np.array(H))
        return (brake.band_level(f, brake.spl_db(est), (100, 1000)), brake.band_level(f, brake.spl_db(np.sqrt(Pp)), (100, 1000)))

    e, m = run(rng.standard_normal((3, n)))
    assert abs(e - m) < 0.2
    common = rng.standard_normal(n)
    e, m = run(np.array([common, common, common]))
    assert abs(e - m) > 0.5  # the uncorrelated-directions assumption is what Eq 3.4 rests on


def test_band_level_and_bad_input(tmp_path):
    f = np.array([100.0, 200.0, 300.0])
    assert np.isclose(brake.band_level(f, [60.0, 60.0, 0.0], (100, 300)), 10 * np.log10(2e6 + 1))
    for bad in (lambda: brake.combined_level_change(-1.0, 2.5, 0.1), lambda: brake.speed_level_change(0.0, 1.3),
                lambda: brake.combined_level_change(5.0, 2.5, -0.1), lambda: brake.band_level(f, [1, 2, 3], (50, 300)),
                lambda: brake.gamma_from_frf(f, f, f, (100, 2000)), lambda: brake.source_amplitude_scale(pressure=5.0),
                lambda: brake.band_level([50.0, 1200.0], [40.0, 40.0], (100, 1000))):  # no line inside the band
        with pytest.raises(InputError):
            bad()
    p = tmp_path / "h.csv"
    p.write_text("frequency_hz,Ht_re,Ht_im\n100,1,0\n200,1,0\n")
    with pytest.raises(InputError, match="no column 'Hn'"):
        read_spectra(p, ["Ht", "Hn"])
    p.write_text("frequency_hz,Ht,Hn\n100,1,x\n")
    with pytest.raises(InputError, match="not a number"):
        read_spectra(p, ["Ht", "Hn"])


def test_uff58_and_csv_inputs_agree(tmp_path):
    import pyuff

    f = np.linspace(50.0, 1100.0, 500)
    Hn = 1.0 / (1.0 - (f / 300.0) ** 2 + 0.1j)
    Ht = 0.2 / (1.0 - (f / 700.0) ** 2 + 0.1j)
    uff = pyuff.UFF(str(tmp_path / "h.uff"))
    recs = [pyuff.prepare_58(binary=1, func_type=4, rsp_node=1, rsp_dir=3, ref_node=1, ref_dir=3, id1=name,
                             x=f, data=H.astype(complex), ordinate_spec_data_type=8, abscissa_spec_data_type=18,
                             orddenom_spec_data_type=13) for name, H in (("Ht", Ht), ("Hn", Hn))]
    uff.write_sets(recs, mode="add")
    csvp = tmp_path / "h.csv"
    csvp.write_text("frequency_hz,Ht_re,Ht_im,Hn_re,Hn_im\n" + "\n".join(
        f"{a},{b.real},{b.imag},{c.real},{c.imag}" for a, b, c in zip(f, Ht, Hn)))
    g_uff = brake.gamma_from_frf(*(lambda f, d: (f, d["Ht"], d["Hn"]))(*read_spectra(tmp_path / "h.uff", ["Ht", "Hn"])))
    g_csv = brake.gamma_from_frf(*(lambda f, d: (f, d["Ht"], d["Hn"]))(*read_spectra(csvp, ["Ht", "Hn"])))
    assert np.isclose(g_uff, g_csv, rtol=1e-9) and np.isclose(g_csv, brake.gamma_from_frf(f, Ht, Hn))
    proc = subprocess.run([sys.executable, "-m", "orchestrator.cli", "brake", "gamma", "--frf", str(tmp_path / "h.uff"),
                           "--out", str(tmp_path / "g")], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert f"{g_csv:.6g}" in proc.stdout and (tmp_path / "g" / "brake_gamma.png").exists()


def test_cli_estimate_and_errors(tmp_path):
    f = np.arange(50.0, 1101.0, 10.0)
    acc = tmp_path / "a.csv"
    acc.write_text("frequency_hz,ax,ay,az\n" + "\n".join(f"{x},1.0,2.0,0.5" for x in f))
    tf = tmp_path / "h.csv"
    tf.write_text("frequency_hz,H_ax,H_ay,H_az\n" + "\n".join(f"{x},0.01,0.005,0.02" for x in f))
    out = tmp_path / "e"
    proc = subprocess.run([sys.executable, "-m", "orchestrator.cli", "brake", "estimate", "--accel", str(acc),
                           "--tf", str(tf), "--out", str(out)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    p = np.sqrt(1e-4 + 1e-4 + 1e-4)
    line = 20 * np.log10(p / 20e-6)
    n_band = np.sum((f >= 100) & (f <= 1000))
    assert f"band total {line + 10 * np.log10(n_band):.2f} dB" in proc.stdout
    assert (out / "brake_estimate.png").exists()
    proc = subprocess.run([sys.executable, "-m", "orchestrator.cli", "brake", "estimate", "--accel", str(acc),
                           "--tf", str(tf), "--fmax", "5000", "--out", str(tmp_path / "x")],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "not the band" in proc.stderr and "Traceback" not in proc.stderr
    proc = subprocess.run([sys.executable, "-m", "orchestrator.cli", "brake", "pressure", "--pressure=-1:5:1",
                           "--pressure-ref", "2.5", "--out", str(tmp_path / "y")], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 2 and "positive" in proc.stderr


def test_cli_normalised_band_totals_from_measured_spectra(tmp_path):
    """Spectra that follow Eq 3.2 exactly (a flat shape shifted by ΔL) come back on the Eq 3.2 curve."""
    import csv

    f = np.arange(50.0, 1201.0, 5.0)
    P = [2.5, 3.0, 4.0, 5.0]
    shape = 40.0 - 10 * np.log10(1 + (f / 300.0) ** 2)
    spec = tmp_path / "spl.csv"
    with open(spec, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["frequency_hz"] + [str(p) for p in P])
        for k, x in enumerate(f):
            w.writerow([x] + [shape[k] + brake.combined_level_change(p, 2.5, 0.1) for p in P])
    out = tmp_path / "o"
    proc = subprocess.run([sys.executable, "-m", "orchestrator.cli", "brake", "pressure", "--pressure", "2.5:5:0.5",
                           "--pressure-ref", "2.5", "--spectra", str(spec), "--out", str(out)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    with open(out / "brake_pressure_measured.csv") as fh:
        rows = list(csv.DictReader(fh))
    for r in rows:
        assert abs(float(r["normalised_db"]) - float(r["eq3_2_db"])) < 1e-9
    proc = subprocess.run([sys.executable, "-m", "orchestrator.cli", "brake", "pressure", "--pressure", "2.5:5:0.5",
                           "--pressure-ref", "2.0", "--spectra", str(spec), "--out", str(tmp_path / "p")],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "reference pressure 2" in proc.stderr


def test_cli_units_in_columns_and_binary_inputs(tmp_path, capsys):
    """The operating point's column names its unit; a binary file given as CSV is one clear line."""
    import csv

    from orchestrator.cli import main

    out = tmp_path / "o"
    assert main(["brake", "pressure", "--pressure", "2.5:5:0.5", "--pressure-ref", "2.5", "--out", str(out)]) == 0
    assert main(["brake", "speed", "--speed", "5:10:1", "--speed-ref", "5", "--speed-unit", "km/h",
                 "--out", str(out)]) == 0
    with open(out / "brake_pressure.csv") as fh:
        assert next(csv.reader(fh))[0] == "pressure_bar"
    with open(out / "brake_speed.csv") as fh:
        assert next(csv.reader(fh))[0] == "speed_km_per_h"
    capsys.readouterr()
    (tmp_path / "m.csv").write_bytes(bytes(range(256)))
    (tmp_path / "z.csv").write_bytes(b"PK\x03\x04\x00\x00")
    for option, path, why in (("--spectra", "m.csv", "not UTF-8 text"), ("--measured", "z.csv", "it contains NUL bytes")):
        assert main(["brake", "pressure", "--pressure", "2.5:5:0.5", "--pressure-ref", "2.5", option,
                     str(tmp_path / path), "--out", str(tmp_path / "bad")]) == 2
        err = capsys.readouterr().err
        assert f"{path}: not a CSV file ({why}" in err and err.count("\n") == 1, err
        assert not (tmp_path / "bad").exists()

