"""Every relative link and image in README.md, ARCHITECTURE.md and docs/*.md
names a file of the repository (ctest: docs_links)."""
import pathlib
import re
import sys

root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else ".").resolve()
pages = [root / "README.md", root / "ARCHITECTURE.md", *sorted((root / "docs").glob("*.md"))]
link = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")
broken = []
for page in pages:
    code = False
    for n, line in enumerate(page.read_text().splitlines(), 1):
        if line.startswith("```"):
            code = not code
        if code:
            continue
        for target in link.findall(line):
            if re.match(r"^(https?:|mailto:|#)", target):
                continue
            path = (page.parent / target.split("#")[0]).resolve()
            if not path.exists():
                broken.append(f"{page.relative_to(root)}:{n}: {target} (no such file)")
print("\n".join(broken) if broken else f"{len(pages)} pages, every link resolves")
sys.exit(1 if broken else 0)
