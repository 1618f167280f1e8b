#!/usr/bin/env python3
"""Checks meshfix's HTML pages (issue #11) as a reviewer's tools see them.

usage: validate_html.py MESHFIX OUTDIR

Writes `check --html` and `flow --html` pages of the bundled fixtures into OUTDIR, then:
- parses each with html5lib in strict mode (the WHATWG HTML5 parsing algorithm; any
  parse error fails);
- requires one table row per report entry and decodes every thumbnail as a PNG of the
  stated size (signature, IHDR, CRCs, zlib stream);
- when Debian's chromium is present (.ci/run installs it), opens each page headless
  with no network: the script must run (its page counter is filled in) without a
  console message, and a screenshot of the flow page is kept in OUTDIR.
"""
import base64
import json
import os
import re
import shutil
import struct
import subprocess
import sys
import tempfile
import zlib

import html5lib


def run(cmd):
    out = subprocess.run(cmd, capture_output=True, text=True)
    if out.returncode not in (0, 1):
        sys.exit('%s failed (%d): %s' % (cmd, out.returncode, out.stderr[-2000:]))


def check_png(data, size):
    assert data[:8] == b'\x89PNG\r\n\x1a\n', 'PNG signature'
    pos, idat, ihdr = 8, b'', None
    while pos < len(data):
        (n,) = struct.unpack('>I', data[pos:pos + 4])
        kind, body = data[pos + 4:pos + 8], data[pos + 8:pos + 8 + n]
        (crc,) = struct.unpack('>I', data[pos + 8 + n:pos + 12 + n])
        assert zlib.crc32(kind + body) == crc, 'chunk CRC'
        if kind == b'IHDR':
            ihdr = struct.unpack('>IIBBBBB', body)
        elif kind == b'IDAT':
            idat += body
        pos += 12 + n
    w, h, depth, colour = ihdr[:4]
    assert (w, h) == (size, size), (w, h)
    assert (depth, colour) == (8, 2), 'RGB 8-bit'
    raw = zlib.decompress(idat)
    assert len(raw) == h * (1 + 3 * w), 'pixel data size'


def check_page(page, report):
    with open(page, 'rb') as f:
        text = f.read()
    parser = html5lib.HTMLParser(strict=True)
    parser.parse(text)  # raises on the first parse error
    text = text.decode('utf-8')
    rows = text.count('<tr data-tags=')
    files = json.load(open(report))['files']
    assert rows == len(files), 'rows %d, files %d' % (rows, len(files))
    size = int(re.search(r'<img [^>]*width="(\d+)"', text).group(1))
    pics = re.findall(r'src="data:image/png;base64,([^"]+)"', text)
    assert pics, 'thumbnails present'
    for p in pics:
        check_png(base64.b64decode(p), size)
    assert not re.search(r'(src|href)="(?!data:)', text), 'only data: URIs'
    print('%s: valid HTML5, %d rows, %d PNG thumbnails of %d px' % (page, rows, len(pics), size))
    return rows


def chromium(page, rows, shot=None):
    exe = shutil.which('chromium')
    if not exe:
        print('chromium not installed: browser check skipped')
        return
    with tempfile.TemporaryDirectory() as d:
        flags = [exe, '--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
                 '--disable-background-networking', '--disable-component-update', '--disable-sync',
                 '--user-data-dir=' + os.path.join(d, 'u'), '--enable-logging=stderr', '--v=0']
        url = 'file://' + os.path.abspath(page)
        out = subprocess.run(flags + ['--dump-dom', url], capture_output=True, text=True, timeout=120)
        console = [l for l in out.stderr.splitlines() if ':CONSOLE' in l]
        assert not console, 'console messages: %s' % console
        m = re.search(r'id="pageinfo">(\d+) of (\d+) rows', out.stdout)
        assert m and int(m.group(2)) == rows, 'the script ran and counted the rows'
        if shot:
            subprocess.run(flags + ['--hide-scrollbars', '--window-size=1400,1100', '--screenshot=' + shot, url],
                           capture_output=True, timeout=120)
            assert os.path.getsize(shot) > 0
            print('screenshot:', shot)
    print('%s: opened in chromium, no console message' % page)


def main():
    meshfix, out = sys.argv[1], sys.argv[2]
    os.makedirs(out, exist_ok=True)
    check, check_json = os.path.join(out, 'check.html'), os.path.join(out, 'check.json')
    run([meshfix, 'check', 'fixtures', '--html', check, '--report', check_json, '-q'])
    flow, flow_json = os.path.join(out, 'flow.html'), os.path.join(out, 'flow.json')
    flowed = os.path.join(out, 'flowed')
    shutil.rmtree(flowed, ignore_errors=True)
    run([meshfix, 'flow', '--until-embedded', 'fixtures/meshes', '--out', flowed, '--html', flow,
         '--report', flow_json, '-q'])
    chromium(check, check_page(check, check_json))
    chromium(flow, check_page(flow, flow_json), shot=os.path.join(out, 'flow-page.png'))


if __name__ == '__main__':
    main()
