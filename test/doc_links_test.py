#!/usr/bin/env python3
"""Every link between the repository's Markdown pages resolves.

    doc_links_test.py REPO_ROOT

Checks README.md, CHANGELOG.md, docs/**/*.md and the other tracked *.md files: each relative
link [text](path) or [text](path#anchor) names a file or folder that exists, and an anchor names a
heading of the target page (GitHub's rule: lower case, punctuation but '-' and '_' dropped, spaces
to '-'; a repeated heading gets -1, -2, ...). Links to the web, and to ../shared (the SPEC, outside
the repository), are not checked. Prints each broken link as FILE:LINE: LINK (why) and exits 1.
"""
import os
import re
import subprocess
import sys

LINK = re.compile(r"(?<!!)\[[^\]]*\]\(([^)\s]+)\)")
IMAGE = re.compile(r"!\[[^\]]*\]\(([^)\s]+)\)")
FENCE = re.compile(r"^\s*(```|~~~)")


def anchors(path, cache={}):
    if path not in cache:
        seen, out = {}, set()
        fenced = False
        for line in open(path, encoding="utf-8"):
            if FENCE.match(line):
                fenced = not fenced
                continue
            m = re.match(r"^(#{1,6})\s+(.*?)\s*#*\s*$", line)
            if fenced or not m:
                continue
            text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", m.group(2))  # a link's text
            slug = re.sub(r"[^\w\- ]", "", text.strip().lower(), flags=re.UNICODE).replace(" ", "-")
            n = seen.get(slug, 0)
            seen[slug] = n + 1
            out.add(slug if n == 0 else "%s-%d" % (slug, n))
        cache[path] = out
    return cache[path]


def main():
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    root = os.path.abspath(sys.argv[1])
    try:
        files = subprocess.run(["git", "-C", root, "ls-files", "--cached", "--others", "--exclude-standard", "*.md"],
                               capture_output=True, text=True, check=True).stdout.split()
    except (OSError, subprocess.CalledProcessError):
        files = [os.path.relpath(os.path.join(d, f), root) for d, _, fs in os.walk(root) for f in fs
                 if f.endswith(".md") and "/build" not in d]
    files = [f for f in files if os.path.isfile(os.path.join(root, f))]
    broken, checked = [], 0
    for rel in sorted(files):
        page = os.path.join(root, rel)
        fenced = False
        for number, line in enumerate(open(page, encoding="utf-8"), 1):
            if FENCE.match(line):
                fenced = not fenced
            if fenced:
                continue
            line = re.sub(r"`[^`]*`", "", line)  # code spans hold no links
            for m in list(LINK.finditer(line)) + list(IMAGE.finditer(line)):
                target = m.group(1)
                if re.match(r"^[a-z][a-z0-9+.-]*:", target) or target.startswith("//"):
                    continue  # the web, mailto:
                path, _, anchor = target.partition("#")
                if path.startswith("../shared") or "/../shared/" in path or (
                        path.startswith("../") and rel.count("/") == 0):
                    continue  # outside the repository
                dest = page if not path else os.path.normpath(os.path.join(os.path.dirname(page), path))
                checked += 1
                if not dest.startswith(root) and not path.startswith("../../shared"):
                    broken.append("%s:%d: %s (outside the repository)" % (rel, number, target))
                elif not os.path.exists(dest):
                    broken.append("%s:%d: %s (no such file)" % (rel, number, target))
                elif anchor and dest.endswith(".md") and anchor not in anchors(dest):
                    broken.append("%s:%d: %s (no heading #%s in %s)" % (rel, number, target, anchor,
                                                                        os.path.relpath(dest, root)))
    print("doc_links_test: %d links in %d pages, %d broken" % (checked, len(files), len(broken)))
    for b in broken:
        print("  " + b)
    sys.exit(1 if broken else 0)


if __name__ == "__main__":
    main()
