"""The explorer's JSON API and server: equal to the CLI, 4xx for bad input, loopback only, clean shutdown."""

from __future__ import annotations

import json
import math
import re
import os
import signal
import socket
import subprocess
import sys
import urllib.error
import urllib.request
from pathlib import Path

import numpy as np
import pytest

from kiriskin import catalogue, designio
from kiriskin.cli import main
from kiriskin.configuration import configure
from kiriskin.explore import api

#: closed form vs the rigid 3D construction (round-off of a few trigonometric evaluations)
STRAIN_TOL = 1e-12
SRC = str(Path(__file__).resolve().parents[1] / "src")


def cli(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err




def get(srv, path):
    """(status, body bytes, content type) of a GET."""
    try:
        with urllib.request.urlopen(srv.url.rstrip("/") + path, timeout=30) as r:
            return r.status, r.read(), r.headers.get("Content-Type")
    except urllib.error.HTTPError as exc:
        return exc.code, exc.read(), exc.headers.get("Content-Type")


@pytest.mark.parametrize("name", catalogue.names())
def test_show_equals_cli_json_for_every_catalogue_design(capsys, srv, name):
    rc, out, _ = cli(capsys, "show", name, "--json")
    assert rc == 0
    assert api.show({"design": name}) == json.loads(out)
    status, body, ctype = get(srv, f"/api/show?design={name}")
    assert status == 200 and ctype == "application/json"
    assert body.decode() == out.strip()  # byte for byte the line the CLI prints
    # the same design by its keys gives the same object
    d = catalogue.get(name)
    status, body, _ = get(srv, "/api/show?" + "&".join(f"{k}={v}" for k, v in api.design_query(d).items()))
    assert status == 200 and body.decode() == out.strip()


def test_show_by_keys_equals_cli_on_the_same_design_file(capsys, tmp_path, srv):
    path = tmp_path / "d.toml"
    path.write_text('family = "asymmetric"\nwx = 0\nwy = 0\nl = [0.2, 0.7, 0.2, 0.7]\n'
                    'lam = [0.45, 0.8, 0.45, 0.45]\nLx = 25\nLy = 20\nunit = "mm"\n')
    rc, out, _ = cli(capsys, "show", str(path), "--json")
    status, body, _ = get(srv, "/api/show?family=asymmetric&wx=0&wy=0&l=0.2,0.7,0.2,0.7&lam=0.45,0.8,0.45,0.45"
                               "&Lx=25&Ly=20&unit=mm")
    assert rc == 0 and status == 200 and body.decode() == out.strip()


BAD_KEYS = {
    "nan": {"family": "asymmetric", "wx": "NaN", "wy": "0", "l": "0.2,0.7,0.2,0.7", "lam": "0.45,0.85,0.45,0.45"},
    "range": {"family": "asymmetric", "wx": "0", "wy": "0", "l": "0.2,0.7,0.2,0.7", "lam": "0.45,1.6,0.45,0.45"},
    "family": {"family": "antisymmetric", "wx": "0", "wy": "0", "l": "0.3,0.3,0.3,0.3", "lam": "0.5,0.5,0.5,0.5"},
    "length": {"family": "symmetric", "wx": "0", "wy": "0", "l": "0.3,-0.3,0.3,0.3", "lam": "0.5,0.5,0.5,0.5"},
    "count": {"family": "symmetric", "wx": "0", "wy": "0", "l": "0.3,0.3,0.3", "lam": "0.5,0.5,0.5,0.5"},
    "word": {"family": "symmetric", "wx": "abc", "wy": "0", "l": "0.3,0.3,0.3,0.3", "lam": "0.5,0.5,0.5,0.5"},
}


def _toml(q: dict) -> str:
    """The same keys as a TOML design file (numbers as TOML numbers, words as strings)."""
    def val(v: str) -> str:
        try:
            float(v)
        except ValueError:
            return json.dumps(v)
        return v.lower() if v.lower() == "nan" else v
    return "".join(f"{k} = " + ("[" + ", ".join(map(val, v.split(","))) + "]" if k in ("l", "lam") else val(v))
                   + "\n" for k, v in q.items())


@pytest.mark.parametrize("case", sorted(BAD_KEYS))
def test_bad_keys_get_400_with_the_cli_message(capsys, tmp_path, srv, case):
    q = BAD_KEYS[case]
    path = tmp_path / "bad.toml"
    path.write_text(_toml(q))
    rc, _, err = cli(capsys, "show", str(path), "--json")
    assert rc == 2
    cli_msg = err.strip()
    assert cli_msg.startswith(f"kiriskin show: error: {path}: ")
    for endpoint in ("show", "state", "curves", "cut", "download"):
        status, body, ctype = get(srv, f"/api/{endpoint}?" + "&".join(f"{k}={v}" for k, v in q.items()))
        assert status == 400 and ctype == "application/json", (endpoint, status, body)
        msg = json.loads(body)["error"]
        assert "\n" not in msg
        assert f"kiriskin show: error: {msg.replace('query', str(path), 1)}" == cli_msg


def test_unknown_name_gets_400_with_exactly_the_cli_message(capsys, srv):
    rc, _, err = cli(capsys, "show", "XX", "--json")
    status, body, _ = get(srv, "/api/show?design=XX")
    assert rc == 2 and status == 400
    assert err.strip() == f"kiriskin show: error: {json.loads(body)['error']}"


@pytest.mark.parametrize("path", ["/api/state?design=AP&theta=0.46", "/api/state?design=AP&theta=nan",
                                  "/api/state?design=AP&theta=-0.1", "/api/state?design=AP&what=cube",
                                  "/api/state?design=AP&what=sheet&n=0", "/api/state?design=AP&what=sheet&n=1.5",
                                  "/api/state?design=AP&what=sheet&n=100&m=100", "/api/curves?design=AP&num=1",
                                  "/api/show?design=AP&lam=1", "/api/show?design=AP&design=SN",
                                  "/api/download?design=AP&format=exe", "/api/show?design=../x.toml",
                                  "/api/show", "/api/map?file=../../etc/passwd.nc", "/api/map/pick?file=x.nc",
                                  "/api/state?design=NM&what=tube&theta=0.2",
                                  "/api/download?design=NM&format=stl&what=tube&theta=0.2"])
def test_bad_input_is_a_4xx_never_a_500(srv, path):
    status, body, _ = get(srv, path)
    if "NM&what=tube" in path and "state" in path:  # NM cannot fold: its state shows the flat tube, and says so
        st = json.loads(body)
        assert status == 200 and st["geometry_error"] is None and "cannot fold rigidly" in st["geometry_note"]
        return
    assert 400 <= status < 500, (path, status, body)
    msg = json.loads(body)["error"]
    assert msg and "\n" not in msg


def test_static_page_and_no_escape_from_the_package(srv):
    status, body, ctype = get(srv, "/")
    assert status == 200 and ctype.startswith("text/html") and b"kiriskin explore" in body
    for p in ("/static/../api.py", "/static/%2e%2e/api.py", "/static/.hidden", "/nope"):
        assert get(srv, p)[0] == 404


@pytest.mark.parametrize("name", ["SN", "AP", "FIG4"])
def test_state_at_theta_matches_the_3d_construction(name):
    d = catalogue.get(name)
    for theta in (0.0, 0.1, 0.8 * min(d.lam)):
        s = api.state({"design": name, "theta": repr(theta)})
        ex, ey = configure(d, theta).strains  # independent route: lattice of the rigidly placed panels
        assert s["at_theta"]["eps_x"] == pytest.approx(ex, abs=STRAIN_TOL)
        assert s["at_theta"]["eps_y"] == pytest.approx(ey, abs=STRAIN_TOL)
        assert s["show"] == api.show({"design": name})
        g = s["geometry"]
        pts = np.array(g["positions"]).reshape(-1, 3)
        assert len(g["hinge_type"]) * 3 == len(g["triangles"]) and set(g["hinge_type"]) == {0, 1, 2, 3, 4}
        # the tips' highest z over L is the largest pop-up height h̄ (Eq. 4)
        hmax = max(v for v in s["at_theta"]["h"])
        assert pts[:, 2].max() / api.DEFAULT_L_MM == pytest.approx(hmax, abs=1e-9)


def test_state_of_an_inadmissible_design_names_the_condition():
    s = api.state({"family": "asymmetric", "wx": "0", "wy": "0", "l": "0.2,0.7,0.2,0.7",
                   "lam": "0.45,0.9,0.45,0.45"})
    adm = s["admissibility"]
    assert not adm["admissible"] and adm["violated"][0] == "TR-NW"
    bad = [c for c in adm["conditions"] if not c["satisfied"]]
    assert all(c["margin"] == pytest.approx(c["rhs"] - c["lhs"], abs=1e-15) and c["margin"] < 0 for c in bad)
    assert s["geometry"] is None and "inadmissible" in s["geometry_error"]
    assert s["at_theta"]["eps_x"] is None and s["show"]["theta_star"] is None


def test_a_design_without_the_global_mechanism_is_shown_flat_and_says_why():
    """NM's 3D view folded although NM cannot fold rigidly (issue 28 item 12): its geometry is the
    flat pattern, with a note; the values at θ are still the closed forms'; SN folds as before."""
    nm = api.state({"design": "NM", "theta": "0.3"})
    z = np.asarray(nm["geometry"]["positions"], float).reshape(-1, 3)[:, 2]
    assert nm["geometry_theta"] == 0.0 and np.all(z == 0.0)
    assert "cannot fold rigidly" in nm["geometry_note"] and nm["geometry_error"] is None
    assert nm["theta"] == pytest.approx(0.3)
    sn = api.state({"design": "SN", "theta": "0.3"})
    z = np.asarray(sn["geometry"]["positions"], float).reshape(-1, 3)[:, 2]
    assert sn["geometry_theta"] == pytest.approx(0.3) and sn["geometry_note"] is None and z.max() > 1.0


def test_tube_geometry_has_the_prism_section():
    s = api.state({"design": "AP", "what": "tube"})
    g = s["geometry"]
    assert g["counts"] == [5, 4]
    assert len(g["hinge_type"]) == 800


def test_curves_equal_the_kinematics_and_mark_theta_star():
    from kiriskin.kinematics import design_state

    c = api.curves({"design": "SP", "num": "11"})
    d = catalogue.get("SP")
    th = np.linspace(0, min(d.lam), 11)
    s = design_state(d, th)
    assert c["theta"] == th.tolist()
    assert np.allclose(c["eps_x"], s.eps_x, rtol=0, atol=0) and np.allclose(c["A"], s.A.T, rtol=0, atol=0)
    assert c["nu"][0] is None  # εx = 0 at θ = 0: ν undefined
    assert c["theta_star"] == api.show({"design": "SP"})["theta_star"]


def test_downloads_are_read_back_by_independent_readers(srv, tmp_path):
    import io
    import tomllib

    import ezdxf

    from kiriskin.fab.mesh import read_glb

    status, body, ctype = get(srv, "/api/download?design=AP&format=toml")
    assert status == 200 and ctype == "application/toml"
    assert designio.design_from_mapping(tomllib.loads(body.decode())) == catalogue.get("AP")
    dxf = api.download({"design": "AP", "format": "dxf", "what": "cell"})
    assert dxf.filename == "ap_cell.dxf"
    doc = ezdxf.read(io.StringIO(dxf.data.decode("utf-8")))
    assert {"CUT", "PERFORATE"} <= {layer.dxf.name for layer in doc.layers}
    cut = api.cut({"design": "AP"})
    n_cut = len(doc.modelspace().query('LWPOLYLINE[layer=="CUT"]')) + len(doc.modelspace().query('LINE[layer=="CUT"]'))
    assert n_cut >= len(cut["layers"]["CUT"])
    glb = api.download({"design": "AP", "format": "glb", "what": "sheet", "n": "2", "m": "2", "theta": "0.3"})
    path = tmp_path / glb.filename
    path.write_bytes(glb.data)
    pts, tris = read_glb(path)
    s = api.state({"design": "AP", "what": "sheet", "n": "2", "m": "2", "theta": "0.3"})
    assert len(tris) == len(s["geometry"]["hinge_type"])
    # read back in mm, z up (the file: metres, +Y up, float32): the highest tip is the largest pop-up height
    assert pts[:, 2].max() == pytest.approx(max(s["at_theta"]["h"]) * api.DEFAULT_L_MM, rel=1e-6)


def test_maps_list_view_and_pick(tmp_path):
    from kiriskin.maps import presets, store

    study = presets.get("study-a", num=6)
    store.save(store.run(study, progress=False, workers=1), tmp_path / "sub" / "a.nc")
    assert api.maps_list(tmp_path)["maps"] == ["sub/a.nc"]
    v = api.map_view(tmp_path, {"file": "sub/a.nc", "var": "nu"})
    assert v["dims"] == ["wx", "wy"] and len(v["values"]) == 6 and len(v["values"][0]) == 6
    p = api.map_pick(tmp_path, {"file": "sub/a.nc", "wx": "0.21", "wy": "0.09"})
    assert p["point"] == {"wx": pytest.approx(0.2), "wy": pytest.approx(0.1)}
    d = study.design_at(p["point"])
    assert p["show"] == api.show(api.design_query(d))
    # the picked value is the map's value at that grid point
    assert v["values"][1][2] == pytest.approx(p["show"]["nu"], rel=1e-12)


def test_zarr_maps_are_listed_and_viewed(tmp_path):
    from kiriskin.maps import presets, store

    study = presets.get("study-b", num=5)
    store.run(study, tmp_path / "b.zarr", progress=False, workers=1)
    assert api.maps_list(tmp_path)["maps"] == ["b.zarr"]
    v = api.map_view(tmp_path, {"file": "b.zarr", "var": "A2"})
    assert v["dims"] == ["l1", "l2"] and v["var"] == "A2"
    p = api.map_pick(tmp_path, {"file": "b.zarr", "l1": "0.3", "l2": "0.7"})
    d = api.design_of(p["query"])
    assert d.l[0] == d.l[2] == p["point"]["l1"] and d.l[1] == d.l[3] == p["point"]["l2"]  # the tie expanded


def _other_address() -> str | None:
    """A non-loopback address of this machine, if it has one."""
    try:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            s.connect(("192.0.2.1", 9))  # TEST-NET: no packet is sent for a UDP connect
            addr = s.getsockname()[0]
    except OSError:
        return None
    return None if addr.startswith("127.") else addr


def _spawn(*args):
    env = dict(os.environ, PYTHONPATH=SRC + os.pathsep + os.environ.get("PYTHONPATH", ""), OMP_NUM_THREADS="1")
    p = subprocess.Popen([sys.executable, "-m", "kiriskin", "explore", "--no-browser", "--port", "0", *args],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    url = p.stdout.readline().strip()
    return p, url


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_cli_binds_loopback_only_and_stops_cleanly(sig):
    p, url = _spawn("SN")
    try:
        assert url.startswith("http://127.0.0.1:") and url.endswith("/?design=SN"), url
        port = int(url.split(":")[2].split("/")[0])
        with urllib.request.urlopen(url.split("?")[0] + "api/show?design=SN", timeout=30) as r:
            assert json.loads(r.read())["name"] == "SN"
        other = _other_address()
        if other is not None:
            with pytest.raises(OSError):
                socket.create_connection((other, port), timeout=2).close()
        p.send_signal(sig)
        rc = p.wait(timeout=15)
        err = p.stderr.read()
        assert rc == 0 and "Traceback" not in err and "stopped" in err
        with pytest.raises(OSError):  # the port is closed
            socket.create_connection(("127.0.0.1", port), timeout=2).close()
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()


def test_cli_opens_a_design_file_by_its_keys(tmp_path):
    path = designio.write_toml(catalogue.get("FIG4").with_(name="mine"), tmp_path / "mine.toml")
    p, url = _spawn(str(path))
    try:
        from urllib.parse import parse_qs, urlsplit

        q = parse_qs(urlsplit(url).query)
        assert api.design_of(q) == designio.load_one(path)
        assert not math.isnan(api.show(q)["theta_max"])
    finally:
        p.send_signal(signal.SIGINT)
        p.wait(timeout=15)


@pytest.mark.parametrize("name", ["κύτταρο", 'a"; filename="x.exe', "../../evil", "ok name"])
def test_downloads_are_safe_for_any_design_name(srv, name):
    """A design named outside Latin-1, with quotes or with ``../`` downloads with a safe ASCII
    ``filename`` and the name itself as RFC 5987 ``filename*`` (issue 28: the header raised after
    "200 OK" was sent, and quotes and ``../`` passed into it unescaped)."""
    import urllib.parse

    from kiriskin.explore.api import design_query

    q = design_query(catalogue.get("SN").with_(name=name))
    url = srv.url.rstrip("/") + "/api/download?format=toml&" + urllib.parse.urlencode(q)
    with urllib.request.urlopen(url, timeout=30) as r:
        status, header, body = r.status, r.headers.get("Content-Disposition"), r.read()
    assert status == 200 and body.startswith(b"#") or b"family" in body
    ascii_part, star = header.split("; filename*=")
    fname = ascii_part.split('filename="')[1].rstrip('"')
    assert re.fullmatch(r"[A-Za-z0-9._+-]+\.toml", fname) and not fname.startswith(".")
    assert star.startswith("UTF-8''")
    back = urllib.parse.unquote(star[len("UTF-8''"):])
    assert "/" not in back and "\\" not in back and back.endswith(".toml")
    assert back[: -len(".toml")] == name.lower().replace("/", "_")


def test_map_pick_refuses_a_coordinate_outside_the_map(tmp_path):
    """``wy=1e154`` picked the far end of the grid (issue 28); a coordinate beyond the map's range is
    refused by name, one just inside the last grid cell still picks the edge."""
    from kiriskin.errors import KiriskinError
    from kiriskin.maps import presets, store

    store.save(store.run(presets.get("study-a", num=6), progress=False, workers=1), tmp_path / "a.nc")
    for far in ("1e154", "-1e154", "1e3"):
        with pytest.raises(KiriskinError, match="wy must satisfy within the map's range"):
            api.map_pick(tmp_path, {"file": "a.nc", "wx": "0.1", "wy": far})
    p = api.map_pick(tmp_path, {"file": "a.nc", "wx": "0.1", "wy": "0.0"})  # the grid's edge itself
    assert p["point"]["wy"] == pytest.approx(0.0)


def test_the_explorer_uses_kiriskins_one_hinge_palette_and_judges_no_mechanism_of_an_inadmissible_design():
    """The page's curves had their own palette, and an inadmissible design showed "global mechanism: yes"
    in green (issue 28 item 12)."""
    from kiriskin.colours import HINGE_COLOURS

    js = (Path(api.__file__).parent / "static" / "app.js").read_text(encoding="utf-8")
    palette = re.search(r"const HINGE_COLOURS = \[([^\]]*)\]", js).group(1)
    assert re.findall(r'"(#[0-9a-fA-F]{6})"', palette) == [HINGE_COLOURS[k] for k in (1, 2, 3, 4)]
    block = js[js.index('const m = $("mechanism")'):]
    block = block[: block.index("$(\"theta-max\")")]
    assert "!adm.admissible" in block.split("m.className")[1].split(";")[0]  # the verdict's class
    assert "inadmissible" in block
