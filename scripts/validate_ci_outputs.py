#!/usr/bin/env python3
"""Validate meshfix's CI outputs with the parsers of real consumers (run by .ci/run).

    python3 scripts/validate_ci_outputs.py MESHFIX

Runs `MESHFIX check fixtures/ --junit J --sarif S --annotations github` and checks:
- the JUnit XML with `junitparser` (the parser behind many CI plugins): one testcase per
  file of the JSON report, a failure exactly where --fail-on trips (exit code 1 here);
- the SARIF log with Microsoft's `sarif-tools` (`sarif` on PyPI) loading it, and the
  shape GitHub code scanning requires (version 2.1.0, rules with ids, every result's
  ruleId among them, a level, a message and a relative artifact URI);
- the GitHub annotations on stderr: one `::error`/`::warning` line per error/warning
  finding of the report.
Needs: pip install junitparser sarif-tools.
"""

import json
import os
import subprocess
import sys
import tempfile

from junitparser import JUnitXml, Failure
from sarif import loader


def main():
    meshfix = sys.argv[1]
    with tempfile.TemporaryDirectory() as d:
        j, s, r = (os.path.join(d, n) for n in ("r.xml", "r.sarif", "r.json"))
        p = subprocess.run([meshfix, "check", "fixtures/", "--no-timings", "-q", "--report", r,
                            "--junit", j, "--sarif", s, "--annotations", "github", "--no-config"],
                           capture_output=True, text=True)
        assert p.returncode == 1, p.returncode  # fixtures/bad fails to load
        report = json.load(open(r))
        files = {f["path"]: f for f in report["files"]}

        xml = JUnitXml.fromfile(j)
        cases = [c for suite in xml for c in suite]
        assert sorted(c.name for c in cases) == sorted(files), "one testcase per file"
        fail_on = set(report["settings"]["fail_on"])
        assert fail_on == {"error", "intersecting"}, fail_on
        trip_codes = {"IO_ERROR", "PARSE_ERROR", "INVALID_MESH", "TIMEOUT", "NUMERICAL_FAILURE",
                      "INTERNAL_ERROR", "EXPORT_FAILED", "SELF_INTERSECTION", "COMPONENTS_INTERSECT"}
        for c in cases:
            failed = any(isinstance(x, Failure) for x in c.result)
            trips = any(f["code"] in trip_codes for f in files[c.name]["findings"])
            assert failed == trips, c.name
        print("junit: %d testcases, %d failing: ok" % (len(cases), sum(bool(c.result) for c in cases)))

        log = loader.load_sarif_file(s)
        n = log.get_result_count()
        data = json.load(open(s))
        assert data["version"] == "2.1.0"
        run = data["runs"][0]
        ids = [x["id"] for x in run["tool"]["driver"]["rules"]]
        assert len(ids) == len(set(ids))
        expected = sum(len(f["findings"]) for f in report["files"])
        assert n == expected == len(run["results"]), (n, expected)
        for res in run["results"]:
            assert res["ruleId"] in ids and ids[res["ruleIndex"]] == res["ruleId"]
            assert res["level"] in ("error", "warning", "note") and res["message"]["text"]
            uri = res["locations"][0]["physicalLocation"]["artifactLocation"]["uri"]
            assert not uri.startswith("/") and " " not in uri, uri
        print("sarif: %d results, loaded by sarif-tools: ok" % n)

        lines = [l for l in p.stderr.splitlines() if l.startswith("::")]
        want = sum(1 for f in report["files"] for x in f["findings"] if x["severity"] in ("error", "warning"))
        assert len(lines) == want, (len(lines), want)
        for l in lines:
            head, _, msg = l[2:].partition("::")
            cmd, _, props = head.partition(" ")
            assert cmd in ("error", "warning") and props.startswith("file=") and msg, l
        print("annotations: %d lines: ok" % len(lines))


if __name__ == "__main__":
    main()
