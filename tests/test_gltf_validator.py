"""The glTF binaries kiriskin writes pass the Khronos glTF validator (npm ``gltf-validator``, the
reference implementation) with no error and no warning: sheets, tubes, thick solids and a design
at the fold's end."""

from __future__ import annotations

import json

import pytest
from _npm import npm_prefix, run_node

from kiriskin import catalogue
from kiriskin.cli import main
from kiriskin.fab import mesh as fm

_VALIDATE = r"""
const fs = require('fs');
const validator = require('gltf-validator');
(async () => {
  const out = {};
  for (const file of process.argv.slice(2)) {
    const report = await validator.validateBytes(new Uint8Array(fs.readFileSync(file)), {uri: file, maxIssues: 50});
    out[file] = {errors: report.issues.numErrors, warnings: report.issues.numWarnings,
                 infos: report.issues.numInfos, messages: report.issues.messages
                                                 .map(m => `${m.code}: ${m.message} (${m.pointer || ''})`),
                 info: report.info};
  }
  console.log(JSON.stringify(out));
})().catch(e => { console.error(String(e)); process.exit(1); });
"""


@pytest.fixture(scope="module")
def validator(request):
    return npm_prefix(request.config, "gltf-validator")


def _validate(prefix, paths) -> dict:
    return run_node(prefix, _VALIDATE, *[str(p) for p in paths])


def test_kiriskin_glb_files_pass_the_khronos_validator(validator, tmp_path):
    cases = {
        "an_sheet.glb": fm.sheet_mesh(catalogue.get("AN"), 0.3, 3, 3, L=25.0),
        "ap_tube.glb": fm.tube_mesh(catalogue.get("AP"), 0.3, 4, 2, L=25.0),
        "sn_thick.glb": fm.sheet_mesh(catalogue.get("SN"), 0.2, 2, 2, L=25.0, thickness=0.2),
        "sn_flat.glb": fm.sheet_mesh(catalogue.get("SN"), 0.0, 1, 1, L=25.0),
        "fig4_end.glb": fm.sheet_mesh(catalogue.get("FIG4"), min(catalogue.get("FIG4").lam), 2, 2, L=25.0),
    }
    paths = [fm.write_mesh(m, tmp_path / name) for name, m in cases.items()]
    triangles = {str(p): len(m.triangles) for p, m in zip(paths, cases.values())}
    parts = {str(p): len(set(m.hinge_type.tolist())) for p, m in zip(paths, cases.values())}
    assert main(["mesh", "AP", "--theta", "0.3", "-o", str(tmp_path / "cli.glb")]) == 0
    paths.append(tmp_path / "cli.glb")
    reports = _validate(validator, paths)
    assert set(reports) == {str(p) for p in paths}
    for path, rep in reports.items():
        assert (rep["errors"], rep["warnings"], rep["infos"]) == (0, 0, 0), (path, rep["messages"])
        info = rep["info"]
        assert info["version"] == "2.0" and info["hasDefaultScene"] and info["maxAttributes"] == 2  # POSITION, NORMAL
        if path in triangles:  # what the validator read is what was meshed: one draw call per part kind
            assert info["totalTriangleCount"] == triangles[path] and info["drawCallCount"] == parts[path]


def test_the_validator_catches_a_broken_glb(validator, tmp_path):
    """The check can fail: a GLB whose accessor bounds are wrong is an error for the validator."""
    m = fm.sheet_mesh(catalogue.get("SN"), 0.3, 1, 1, L=25.0)
    data = bytearray(fm.glb_bytes(m))
    jlen = int.from_bytes(data[12:16], "little")
    doc = json.loads(bytes(data[20:20 + jlen]))
    doc["accessors"][0]["max"] = [v + 1.0 for v in doc["accessors"][0]["max"]]
    js = json.dumps(doc, separators=(",", ":")).encode()
    js += b" " * (-len(js) % 4)
    rest = bytes(data[20 + jlen:])
    total = 12 + 8 + len(js) + len(rest)
    bad = total.to_bytes(4, "little")
    broken = bytes(data[:8]) + bad + len(js).to_bytes(4, "little") + bytes(data[16:20]) + js + rest
    path = tmp_path / "broken.glb"
    path.write_bytes(broken)
    rep = _validate(validator, [path])[str(path)]
    assert rep["errors"] >= 1, rep
