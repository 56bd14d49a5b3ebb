"""The AVX2 cap of scenarios/cpu_kind.py names to OpenCV only the features the CPU has, so that a capped
process prints nothing of its own on stderr (the one-line error messages stay one line)."""

import subprocess
import sys

from scenarios.cpu_kind import OPENCV_FEATURES, cpu_flags, env_for, opencv_disable

ICE_LAKE = {"avx2", "avx512f", "avx512cd", "avx512bw", "avx512dq", "avx512vl", "avx512_vnni", "avx512ifma",
            "avx512vbmi", "avx512_vbmi2", "avx512_bitalg", "avx512_vpopcntdq"}


def test_only_the_features_the_cpu_has_are_disabled():
    assert opencv_disable(ICE_LAKE) == "AVX512-SKX,AVX512-CLX,AVX512-CNL,AVX512-ICL"
    assert opencv_disable(ICE_LAKE | {"avx_vnni"}) == ",".join(OPENCV_FEATURES)
    assert opencv_disable({"avx2", "fma"}) == ""
    assert opencv_disable(None) == ",".join(OPENCV_FEATURES)  # flags unknown: name them all


def test_cpu_flags_are_read_from_the_flags_line(tmp_path):
    info = tmp_path / "cpuinfo"
    info.write_text("processor\t: 0\nflags\t\t: fpu avx2 avx512f\nbugs\t\t: spectre_v1\n")
    assert cpu_flags(info) == {"fpu", "avx2", "avx512f"}
    assert cpu_flags(tmp_path / "absent") is None
    assert "OPENCV_CPU_DISABLE" not in env_for("native")


def test_a_capped_process_prints_nothing_on_stderr():
    proc = subprocess.run([sys.executable, "-m", "scenarios.cpu_kind", "avx2", sys.executable, "-c", "import cv2"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr
