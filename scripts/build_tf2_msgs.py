"""Build the ``tf2_msgs`` message package into a virtual environment that lacks it.

PyPI has the ROS 2 Jazzy rclpy wheels, geometry_msgs and the rosidl generators, but no
tf2_msgs, and rclpy can only publish a type whose generated type support it can load.
This script writes the interface definition below (TFMessage is the only type the stack
publishes; it is one line: an array of geometry_msgs/TransformStamped), runs the rosidl
generators that are installed in the venv (C, Python; type supports C, Fast-CDR C,
introspection C, the set rclpy loads) and compiles them with the system's gcc/g++
against the venv's headers and libraries, as ``rosidl_generate_interfaces`` would:

    <venv>/lib/libtf2_msgs__rosidl_*.so                  (on the venv's LD_LIBRARY_PATH)
    <venv>/lib/python3.11/site-packages/tf2_msgs/        (the Python package)
    <venv>/share/tf2_msgs/msg/TFMessage.msg              (the definition, for readers)
    <venv>/share/ament_index/resource_index/packages/tf2_msgs

The DDS type name is ``tf2_msgs::msg::dds_::TFMessage_`` and the type hash is computed
from the same definition as the distribution's, so RViz, Foxglove and ros2 tools on a ROS
machine see the same type. On a machine that has the distribution's tf2_msgs this script
is not needed and does nothing (``--force`` rebuilds).

Usage: python scripts/build_tf2_msgs.py [--prefix VENV] [--force]
"""

from __future__ import annotations

import argparse
import importlib.metadata as md
import os
import pathlib
import shutil
import subprocess
import sys
import sysconfig
import tempfile

PACKAGE = "tf2_msgs"
# The distribution's tf2_msgs/msg/TFMessage.msg, field for field.
DEFINITIONS = {"TFMessage": "geometry_msgs/TransformStamped[] transforms\n"}
DEPENDENCIES = ("geometry_msgs", "std_msgs", "builtin_interfaces")
TYPESUPPORTS = ("rosidl_typesupport_c", "rosidl_typesupport_fastrtps_c", "rosidl_typesupport_introspection_c")


def _already_installed() -> bool:
    try:
        from tf2_msgs.msg import TFMessage  # noqa: F401
    except ImportError:
        return False
    return True


class _UniqueEntryPoints:
    """rosidl_cli refuses an entry point listed twice, and the wheels install each generator
    both as a wheel and as an egg-info; this hands it each (group, name, value) once."""

    def entry_points(self):
        seen, unique = set(), []
        for dist in md.distributions():
            for ep in dist.entry_points:
                key = (ep.group, ep.name, ep.value)
                if key not in seen:
                    seen.add(key)
                    unique.append(ep)
        return md.EntryPoints(unique)


def generate(src: pathlib.Path, out: pathlib.Path, share: pathlib.Path) -> None:
    import rosidl_cli.entry_points as rosidl_entry_points
    from rosidl_cli.command.generate.api import generate as rosidl_generate

    rosidl_entry_points.importlib_metadata = _UniqueEntryPoints()
    files = [f"{src}:msg/{name}.msg" for name in DEFINITIONS]
    rosidl_generate(package_name=PACKAGE, interface_files=files,
                    include_paths=[str(share / dep) for dep in DEPENDENCIES],
                    output_path=out, types=["c", "py"], typesupports=["c", "fastrtps_c", "introspection_c"])


def _run(cmd: list[str]) -> None:
    subprocess.run(cmd, check=True)


def compile_all(out: pathlib.Path, prefix: pathlib.Path, work: pathlib.Path) -> pathlib.Path:
    """Compile the generated sources; returns the folder of the built Python package."""
    inc = work / "include" / PACKAGE
    (inc / "msg" / "detail").mkdir(parents=True)
    for part in ("c", "fastrtps_c", "introspection_c"):
        for header in (out / part / "msg").rglob("*.h"):
            dest = inc / header.relative_to(out / part)
            dest.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy(header, dest)
    lib = prefix / "lib"
    # Jazzy installs most headers one level down (include/<pkg>/<pkg>/...), Fast-CDR not.
    include = prefix / "include"
    deps_inc = [f"-I{include}"] + [f"-I{include / d}" for d in sorted(os.listdir(include))]
    common = ["-shared", "-fPIC", "-O2", f"-I{work / 'include'}", *deps_inc, f"-L{lib}", f"-Wl,-rpath,{lib}"]
    gen_c = lib / f"lib{PACKAGE}__rosidl_generator_c.so"

    def dep_libs(kind: str) -> list[str]:
        return [f"-l{d}__{kind}" for d in DEPENDENCIES]

    c_detail = out / "c" / "msg" / "detail"
    _run(["gcc", *common, "-o", str(gen_c), *map(str, sorted(c_detail.glob("*.c"))),
          *dep_libs("rosidl_generator_c"), "-lrosidl_runtime_c", "-lrcutils"])
    link_gen = [f"-l{PACKAGE}__rosidl_generator_c"]
    _run(["gcc", *common, "-o", str(lib / f"lib{PACKAGE}__rosidl_typesupport_introspection_c.so"),
          *map(str, (out / "introspection_c" / "msg" / "detail").glob("*.c")), *link_gen,
          *dep_libs("rosidl_typesupport_introspection_c"), "-lrosidl_typesupport_introspection_c",
          "-lrosidl_runtime_c"])
    _run(["g++", *common, "-std=c++17", "-o", str(lib / f"lib{PACKAGE}__rosidl_typesupport_fastrtps_c.so"),
          *map(str, (out / "fastrtps_c" / "msg" / "detail").glob("*.cpp")), *link_gen,
          *dep_libs("rosidl_typesupport_fastrtps_c"), *dep_libs("rosidl_generator_c"),
          "-lrosidl_typesupport_fastrtps_c", "-lrosidl_typesupport_fastrtps_cpp", "-lfastcdr",
          "-lrosidl_runtime_c", "-lrmw", "-lrcutils"])
    _run(["g++", *common, "-std=c++17", "-o", str(lib / f"lib{PACKAGE}__rosidl_typesupport_c.so"),
          *map(str, (out / "c" / "msg").glob("*__type_support.cpp")), *link_gen,
          *dep_libs("rosidl_typesupport_c"), "-lrosidl_typesupport_c", "-lrosidl_runtime_c",
          "-lrcpputils", "-lrcutils"])

    py_inc = [f"-I{sysconfig.get_paths()['include']}"]
    numpy_inc = []
    try:
        import numpy
        numpy_inc = [f"-I{numpy.get_include()}"]
    except ImportError:
        pass
    _run(["gcc", *common, *py_inc, *numpy_inc, "-o", str(lib / f"lib{PACKAGE}__rosidl_generator_py.so"),
          *map(str, (out / "py" / "msg").glob("*_s.c")), *link_gen, *dep_libs("rosidl_generator_py"),
          *dep_libs("rosidl_generator_c"), *dep_libs("rosidl_typesupport_c"),
          "-lrosidl_runtime_c", "-lrcutils"])
    pkg = work / "python" / PACKAGE
    shutil.copytree(out / "py", pkg, ignore=shutil.ignore_patterns("tmp", "*.c"))
    (pkg / "__init__.py").touch()
    for ts in TYPESUPPORTS:
        src = out / "py" / f"_{PACKAGE}_s.ep.{ts}.c"
        _run(["gcc", *common, *py_inc, *numpy_inc, "-o", str(pkg / f"{PACKAGE}_s__{ts}.so"), str(src),
              f"-l{PACKAGE}__rosidl_generator_py", f"-l{PACKAGE}__{ts}", *link_gen,
              *dep_libs("rosidl_generator_py"), *dep_libs("rosidl_generator_c"), *dep_libs(ts),
              "-lrosidl_runtime_c", "-lrosidl_typesupport_c", "-lrmw", "-lrcutils"])
    return pkg


def install(src: pathlib.Path, pkg: pathlib.Path, prefix: pathlib.Path) -> None:
    site = pathlib.Path(sysconfig.get_paths(vars={"base": str(prefix), "platbase": str(prefix)})["purelib"])
    shutil.rmtree(site / PACKAGE, ignore_errors=True)
    shutil.copytree(pkg, site / PACKAGE)
    share = prefix / "share" / PACKAGE / "msg"
    share.mkdir(parents=True, exist_ok=True)
    for name in DEFINITIONS:
        shutil.copy(src / "msg" / f"{name}.msg", share / f"{name}.msg")
    index = prefix / "share" / "ament_index" / "resource_index" / "packages"
    index.mkdir(parents=True, exist_ok=True)
    (index / PACKAGE).touch()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--prefix", default=sys.prefix, help="environment to install into (default: this Python's)")
    ap.add_argument("--force", action="store_true", help="rebuild even if tf2_msgs imports")
    args = ap.parse_args(argv)
    if _already_installed() and not args.force:
        print("tf2_msgs: already importable, nothing to build")
        return 0
    prefix = pathlib.Path(args.prefix).resolve()
    os.environ.setdefault("AMENT_PREFIX_PATH", str(prefix))
    with tempfile.TemporaryDirectory(prefix="tf2_msgs_build_") as tmp:
        work = pathlib.Path(tmp)
        src = work / "src"
        (src / "msg").mkdir(parents=True)
        for name, text in DEFINITIONS.items():
            (src / "msg" / f"{name}.msg").write_text(text)
        out = work / "generated"
        generate(src, out, prefix / "share")
        pkg = compile_all(out, prefix, work)
        install(src, pkg, prefix)
    print(f"tf2_msgs: built and installed into {prefix}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
