"""The loader on FMI 3.0 co-simulation FMUs: arrays presented as scalars, types mapped, instances logged."""

from __future__ import annotations

import zipfile
from pathlib import Path
from xml.etree import ElementTree

import pytest

from ppc_cosim.cosim.fmu_loader import fmi_version, open_fmu, read_fmu_description

FMI2_NAME = {
    "Float64": "Real",
    "Int32": "Integer",
    "Int64": "Integer",
    "Boolean": "Boolean",
    "String": "String",
}
"""The FMI 2.0 type of each FMI 3.0 type (FMI 3.0 standard, section 2.4.7: Float64 is FMI 2.0's Real)."""


def _xml_variables(fmu: Path) -> list[tuple[str, int, str, str, int | None, list[str | None]]]:
    """(name, vr, type, causality, array size or None for a scalar, start per element) of every
    variable, read with ElementTree from the XML."""
    root = ElementTree.fromstring(zipfile.ZipFile(fmu).read("modelDescription.xml"))
    rows = []
    for node in root.find("ModelVariables"):
        dimensions = node.findall("Dimension")
        size = None
        if dimensions:
            size = 1
            for dimension in dimensions:
                size *= int(dimension.get("start"))
        start = node.find("Start").get("value") if node.find("Start") is not None else node.get("start")
        starts = start.split() if start is not None and size else [start] * (size or 1)
        rows.append(
            (node.get("name"), int(node.get("valueReference")), node.tag, node.get("causality"), size, starts)
        )
    return rows


def test_arrays_become_scalars_named_like_fmi2(tiny3_fmu):
    """Each array of n elements is listed as name[1..n] with its array's vr, its element and size, in
    XML order; a scalar stays itself with element 0; types get their FMI 2.0 names."""
    info = read_fmu_description(tiny3_fmu)
    expected = []
    for name, vr, kind, causality, size, starts in _xml_variables(tiny3_fmu):
        common = (vr, FMI2_NAME[kind], causality)
        if size is None:
            expected.append((name, *common, 0, 1, kind, starts[0]))
        else:
            expected += [(f"{name}[{i}]", *common, i, size, kind, starts[i - 1]) for i in range(1, size + 1)]
    got = [
        (v.name, v.vr, v.type, v.causality, v.element, v.size, v.native_type, v.start) for v in info.variables
    ]
    assert got == expected
    assert info.fmi_version == "3.0" and fmi_version(tiny3_fmu) == "3.0"
    assert [v.name for v in info.variables if v.vr == 1] == ["u[1]", "u[2]", "u[3]"]


def _with_extra_variables(fmu: Path, target: Path, extra: str) -> Path:
    """A copy of ``fmu`` with ``extra`` XML appended to its ModelVariables."""
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(target, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "modelDescription.xml":
                data = data.decode().replace("</ModelVariables>", extra + "</ModelVariables>").encode()
            dst.writestr(item.filename, data)
    return target


def test_matrices_are_row_major_and_structural_dimensions_are_resolved(tiny3_fmu, tmp_path):
    """A 2 x 3 array is A[1,1], A[1,2], ... in row-major order (FMI 3.0 section 2.2.6.1) with its starts;
    a Dimension naming a structural parameter takes that parameter's start as its size."""
    extra = (
        '<UInt64 name="n" valueReference="21" causality="structuralParameter" variability="fixed" start="4"/>'
        '<Float64 name="A" valueReference="20" causality="local" variability="continuous"'
        ' start="1 2 3 4 5 6">'
        '<Dimension start="2"/><Dimension start="3"/></Float64>'
        '<Float64 name="w" valueReference="22" causality="local" variability="continuous">'
        '<Dimension valueReference="21"/></Float64>'
    )
    info = read_fmu_description(_with_extra_variables(tiny3_fmu, tmp_path / "extra.fmu", extra))
    by_name = info.by_name()
    matrix = [f"A[{i},{j}]" for i in (1, 2) for j in (1, 2, 3)]
    assert [(by_name[n].element, by_name[n].start) for n in matrix] == [(k, str(k)) for k in range(1, 7)]
    assert [v.name for v in info.variables if v.vr == 22] == ["w[1]", "w[2]", "w[3]", "w[4]"]
    assert by_name["n"].type == "UInt64"  # a type the scenario files cannot set keeps its FMI 3.0 name


def test_an_array_of_unknown_size_is_refused_in_one_line(tiny3_fmu, tmp_path):
    """A Dimension naming a structural parameter without a start (fmpy's reader fails on it, trap 3 of
    pythonfmu3 0.3.4) is an FMUFileError of one line naming the file, no traceback."""
    from ppc_cosim.errors import FMUFileError

    extra = (
        '<UInt64 name="m" valueReference="21" causality="structuralParameter" variability="tunable"/>'
        '<Float64 name="v" valueReference="22" causality="local" variability="continuous">'
        '<Dimension valueReference="21"/></Float64>'
    )
    bad = _with_extra_variables(tiny3_fmu, tmp_path / "bad.fmu", extra)
    with pytest.raises(FMUFileError) as info:
        read_fmu_description(bad)
    message = str(info.value)
    assert message.startswith(f"{bad}: ") and "modelDescription.xml" in message and "\n" not in message


def test_twenty_live_instances_each_keep_their_own_log(tiny3_fmu):
    """20 FMI 3.0 instances live at once; each one's logged error reaches its own LoadedFMU only."""
    loaded = [open_fmu(tiny3_fmu, f"tiny{k}", echo_level=9) for k in range(20)]
    try:
        for k, instance in enumerate(loaded):
            fmu = instance.fmu
            fmu.enterInitializationMode(startTime=0.0, stopTime=1.0)
            fmu.setFloat64([4], [0.0])  # fail_at = 0: the first step fails and logs
            fmu.exitInitializationMode()
            fmu.setFloat64([3], [float(k)])  # k
        for instance in loaded:
            with pytest.raises(Exception) as info:
                instance.fmu.doStep(0.0, 0.1)
            instance.note_status(info.value.status)
        for instance in loaded:
            assert [(r.instance, r.status) for r in instance.log] == [(instance.instance_name, 3)]
            assert instance.log[0].message == "fail_at = 0.0 reached at t = 0.0"
    finally:
        for instance in loaded:
            instance.close()


def test_twenty_instantiate_and_free_cycles(tiny3_fmu):
    """Twenty cycles of open, initialise, step, read and close in one process all give y = k u."""
    for k in range(20):
        instance = open_fmu(tiny3_fmu, "cycle", echo_level=9)
        try:
            fmu = instance.fmu
            fmu.enterInitializationMode(startTime=0.0, stopTime=1.0)
            fmu.setFloat64([3], [float(k)])
            fmu.exitInitializationMode()
            fmu.doStep(0.0, 0.1)
            assert fmu.getFloat64([2], 3) == [0.5 * k, 1.5 * k, 2.5 * k]  # y = k u with u's start 0.5 1.5 2.5
        finally:
            instance.close()
