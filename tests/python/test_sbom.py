"""The FMU's software bill of materials, `documentation/sbom.cdx.json` (CycloneDX 1.5 JSON),
written by the packager (`cargo fmu`).

It must list exactly what is linked into the FMU library. The test finds that set on its own,
from what cargo compiles for the library: `cargo check --lib -p de-actuator --target <host>
--message-format=json` reports every compiled crate, and with an explicit `--target` the
crates built for the library land under `<target-dir>/<target>/`, while procedural macros,
build scripts and their dependencies (which run on the build machine and are not linked) are
built for the host elsewhere. Dev-dependencies are not built at all. Licenses, repositories
and checksums are compared with `cargo metadata` and `Cargo.lock`, read here independently.
"""

import json
import subprocess
import tomllib
import zipfile

import pytest
from cyclonedx.schema import SchemaVersion
from cyclonedx.validation.json import JsonStrictValidator
from license_expression import ExpressionError, get_spdx_licensing

from fmu_driver import FMU_PATH, ROOT

SBOM = "documentation/sbom.cdx.json"
CRATES_IO = "registry+https://github.com/rust-lang/crates.io-index"


@pytest.fixture(scope="module")
def sbom():
    with zipfile.ZipFile(FMU_PATH) as z:
        assert SBOM in z.namelist(), f"{SBOM} is not in the FMU"
        return json.loads(z.read(SBOM))


@pytest.fixture(scope="module")
def host():
    out = subprocess.run(["rustc", "-vV"], capture_output=True, text=True, check=True).stdout
    fields = dict(line.split(": ", 1) for line in out.splitlines() if ": " in line)
    return fields["host"], fields["release"]


@pytest.fixture(scope="module")
def linked(host):
    """(name, version) of every crates.io crate compiled for the library's target."""
    triple, _ = host
    target_dir = ROOT / "target" / "sbom-check"
    out = subprocess.run(
        ["cargo", "check", "--quiet", "--lib", "-p", "de-actuator", "--target", triple,
         "--target-dir", str(target_dir), "--message-format=json"],
        cwd=ROOT, capture_output=True, text=True, check=True).stdout
    for_target, for_host = set(), set()
    for line in out.splitlines():
        m = json.loads(line)
        if m.get("reason") != "compiler-artifact" or not m["package_id"].startswith(CRATES_IO):
            continue
        name, version = m["package_id"].split("#", 1)[1].rsplit("@", 1)
        on_target = all(str(target_dir / triple) in f for f in m["filenames"])
        (for_target if on_target else for_host).add((name, version))
    assert for_target and for_host, "expected crates for the library and for the host"
    return for_target, for_host


def test_the_sbom_is_valid_cyclonedx_1_5():
    """Against the CycloneDX 1.5 JSON schema (strict: no unknown fields), as published by the
    CycloneDX project in cyclonedx-python-lib; every license expression is valid SPDX."""
    with zipfile.ZipFile(FMU_PATH) as z:
        text = z.read(SBOM).decode()
    errors = JsonStrictValidator(SchemaVersion.V1_5).validate_str(text)
    assert errors is None, errors
    spdx = get_spdx_licensing()
    doc = json.loads(text)
    for c in doc["components"] + [doc["metadata"]["component"]]:
        for lic in c["licenses"]:
            try:
                errors = spdx.validate(lic["expression"], strict=True).errors
            except (ExpressionError, AttributeError) as e:
                # license-expression 30.4 raises on some malformed keys (Cargo's old "A/B"
                # form) instead of listing them, and fails while doing so.
                errors = [repr(e)]
            assert not errors, (c["name"], lic["expression"], errors)


# The library's path in each FMU: the same library, named after each FMU's model identifier.
BINARY_OF = {
    "DEActuator.fmu": "binaries/linux64/DEActuator.so",
    "DEActuator-fmi3.fmu": "binaries/x86_64-linux/DEActuator.so",
    "DEController.fmu": "binaries/linux64/DEController.so",
}


@pytest.mark.parametrize("fmu", BINARY_OF)
def test_every_fmu_carries_the_sbom_of_its_own_library(fmu, sbom):
    """Each FMU carries the bill of materials of the library it ships, naming that library's
    path in it; the library is the same in all three, so apart from that path the documents
    are the plant's (whose content the other tests check), and each is valid CycloneDX 1.5."""
    with zipfile.ZipFile(FMU_PATH.with_name(fmu)) as z:
        names = z.namelist()
        assert SBOM in names, f"{SBOM} is not in {fmu}"
        text = z.read(SBOM).decode()
        binary = z.read(BINARY_OF[fmu])
        with zipfile.ZipFile(FMU_PATH) as plant:
            assert binary == plant.read(BINARY_OF["DEActuator.fmu"]), "not the plant's library"
    assert JsonStrictValidator(SchemaVersion.V1_5).validate_str(text) is None
    doc = json.loads(text)
    props = {p["name"]: p["value"] for p in doc["metadata"]["component"]["properties"]}
    assert props["de-actuator:binary"] == BINARY_OF[fmu]
    assert props["de-actuator:binary"] in names
    for p in doc["metadata"]["component"]["properties"]:
        if p["name"] == "de-actuator:binary":
            p["value"] = BINARY_OF["DEActuator.fmu"]
    assert doc == sbom


def lock():
    return tomllib.loads((ROOT / "Cargo.lock").read_text())["package"]


def test_the_sbom_is_cyclonedx(sbom, host):
    assert sbom["bomFormat"] == "CycloneDX"
    assert sbom["specVersion"] == "1.5"
    assert sbom["version"] == 1
    meta = sbom["metadata"]["component"]
    assert meta["name"] == "de-actuator"
    assert meta["licenses"] == [{"expression": "MIT"}]
    props = {p["name"]: p["value"] for p in meta["properties"]}
    assert props["de-actuator:binary"] == "binaries/linux64/DEActuator.so"
    assert props["de-actuator:rust-target"] == host[0]
    refs = [c["bom-ref"] for c in sbom["components"]]
    assert len(refs) == len(set(refs))
    # Every component and dependency edge points at a known reference.
    known = set(refs) | {meta["bom-ref"]}
    for d in sbom["dependencies"]:
        assert d["ref"] in known
        assert set(d["dependsOn"]) <= known, d
    # Reproducible: no time stamp, no random serial number.
    assert "serialNumber" not in sbom and "timestamp" not in sbom["metadata"]


def test_the_sbom_lists_exactly_the_linked_crates(sbom, linked, host):
    for_target, for_host = linked
    crates = {(c["name"], c["version"]) for c in sbom["components"] if "purl" in c}
    assert crates == for_target
    # Not the build machine's crates: proc macros (serde_derive), build dependencies (autocfg).
    names = {n for n, _ in crates}
    assert {"serde_derive", "autocfg"} <= {n for n, _ in for_host}
    assert not names & {"serde_derive", "autocfg", "proc-macro2", "syn", "quote"}
    # Not the dev-dependencies nor the packager's crates (both are in Cargo.lock).
    in_lock = {p["name"] for p in lock()}
    assert {"proptest", "zip", "postcard", "nalgebra"} <= in_lock
    assert "proptest" not in names and "zip" not in names
    assert {"nalgebra", "postcard", "serde"} <= names
    # The standard library, linked statically, with the toolchain's version.
    std = [c for c in sbom["components"] if "purl" not in c]
    assert [(c["name"], c["version"]) for c in std] == [("rust-std", host[1])]


def test_components_carry_license_source_and_checksum(sbom):
    meta = json.loads(subprocess.run(
        ["cargo", "metadata", "--format-version", "1", "--locked"], cwd=ROOT,
        capture_output=True, text=True, check=True).stdout)
    pkgs = {(p["name"], p["version"]): p for p in meta["packages"]}
    sums = {(p["name"], p["version"]): p.get("checksum") for p in lock()}
    for c in sbom["components"]:
        if "purl" not in c:
            continue
        key = (c["name"], c["version"])
        p = pkgs[key]
        assert p["source"] == CRATES_IO
        assert c["purl"] == f"pkg:cargo/{c['name']}@{c['version']}"
        assert c["licenses"] == [{"expression": p["license"].replace("/", " OR ")}], key
        assert c["hashes"] == [{"alg": "SHA-256", "content": sums[key]}], key
        ext = {e["type"]: e["url"] for e in c["externalReferences"]}
        assert ext["distribution"] == f"https://crates.io/api/v1/crates/{c['name']}/{c['version']}/download"
        assert ext.get("vcs") == p["repository"], key


def test_the_dependency_graph_follows_the_manifests(sbom):
    """Each component depends on what cargo metadata's resolve says, among linked crates."""
    meta = json.loads(subprocess.run(
        ["cargo", "metadata", "--format-version", "1", "--locked"], cwd=ROOT,
        capture_output=True, text=True, check=True).stdout)
    ids = {p["id"]: f"pkg:cargo/{p['name']}@{p['version']}" for p in meta["packages"]}
    listed = {c["bom-ref"] for c in sbom["components"]} | {sbom["metadata"]["component"]["bom-ref"]}
    resolve = {ids[n["id"]]: n for n in meta["resolve"]["nodes"]}
    for d in sbom["dependencies"]:
        if d["ref"] not in resolve:
            continue
        normal = {ids[x["pkg"]] for x in resolve[d["ref"]]["deps"]
                  if any(k["kind"] is None for k in x["dep_kinds"])}
        got = set(d["dependsOn"]) - {r for r in d["dependsOn"] if r.startswith("rust-std@")}
        # What the SBOM lists is a normal dependency; every linked normal dependency is listed.
        assert got <= normal, d["ref"]
        assert normal & listed <= got, d["ref"]
