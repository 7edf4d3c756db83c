"""The arrows of ARCHITECTURE.md, read off the #include lines: a folder includes only the
folders it may use, Fast DDS headers appear only in core/dds, and the generated wire types only
in the DDS adapters and above. The link graph is checked at configure time
(cmake/DdsrlLayers.cmake); this checks what the sources actually use.
"""
import os
import re

# folder -> the folders it may include directly (its own included); the rest follows by closure.
RULES = {
    "idl": [],
    "envs": [],
    "core/io": [],
    "core/nn": ["core/io"],
    "core": ["core/nn", "core/io"],
    "core/dds": ["core", "idl"],
    "replay": ["core"],
    "learner": ["core"],
    "actor": ["core", "envs"],
    "replay/service": ["replay", "core/dds"],
    "learner/node": ["learner", "core/dds"],
    "actor/node": ["actor", "core/dds"],
    "evaluation": ["core", "envs"],
    "experiment": ["evaluation", "replay/service", "learner/node", "actor/node"],
    "launcher": ["experiment"],
    "bench": ["launcher"],
    "monitor": ["core/dds"],
    "report": ["core/io"],
    "cli": ["bench", "monitor", "report"],
}
SOURCE_SUFFIXES = (".cpp", ".hpp", ".h", ".cc")
FAST_DDS = re.compile(r'#\s*include\s*[<"](fastdds|fastrtps|fastcdr)/')
PROJECT = re.compile(r'#\s*include\s*"([a-z_]+(?:/[a-z_]+)*)/[^"/]+"')


def closure(folder):
    seen, todo = {folder}, list(RULES[folder])
    while todo:
        f = todo.pop()
        if f not in seen:
            seen.add(f)
            todo.extend(RULES[f])
    return seen


def folder_of(path):
    """The longest rule folder that `path` (relative, with /) lies in, or None."""
    best = None
    for f in RULES:
        if path.startswith(f + "/") and (best is None or len(f) > len(best)):
            best = f
    return best


def violations(root):
    problems = []
    for top in RULES:
        base = os.path.join(root, top)
        if not os.path.isdir(base):
            continue
        for dirpath, _, files in os.walk(base):
            for name in files:
                if not name.endswith(SOURCE_SUFFIXES):
                    continue
                rel = os.path.relpath(os.path.join(dirpath, name), root).replace(os.sep, "/")
                folder = folder_of(rel)
                if folder != top:
                    continue  # a deeper rule folder owns it; it is checked from there
                allowed = closure(folder)
                with open(os.path.join(root, rel), encoding="utf-8", errors="replace") as f:
                    for number, line in enumerate(f, 1):
                        if FAST_DDS.search(line) and folder != "core/dds":
                            problems.append(f"{rel}:{number}: Fast DDS header outside core/dds: {line.strip()}")
                        m = PROJECT.search(line)
                        if not m:
                            continue
                        target = folder_of(m.group(1) + "/x")
                        if target is None:
                            continue  # a system or third-party header with a slash
                        if target not in allowed:
                            problems.append(f"{rel}:{number}: {folder} may not include {target}: {line.strip()}")
    return problems


def test_the_sources_keep_the_layers(source):
    problems = violations(source)
    assert not problems, "\n".join(problems)


def test_the_checker_catches_each_kind_of_violation(tmp_path):
    def write(rel, text):
        path = tmp_path / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)

    write("core/model.hpp", '#include "core/nn/mlp.hpp"\n#include <vector>\n')        # fine
    write("core/bad.hpp", '#include "learner/ppo.hpp"\n')                             # upward
    write("learner/ppo.cpp", '#include "idl/ddsrl.h"\n')                               # wire type
    write("replay/table.cpp", '#include <fastdds/dds/topic/Topic.hpp>\n')              # Fast DDS
    write("actor/node/actor_node.cpp", '#include "core/dds/wire.hpp"\n#include "envs/registry.hpp"\n')  # fine
    found = violations(str(tmp_path))
    assert len(found) == 3, found
    assert any("core may not include learner" in p for p in found), found
    assert any("learner may not include idl" in p for p in found), found
    assert any("Fast DDS header outside core/dds" in p for p in found), found
