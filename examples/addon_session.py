# SPDX-License-Identifier: GPL-3.0-or-later
"""How a headless script gets the LinePose add-on into its Blender process, without changing your Blender set-up.

Used by the scripts in examples/ (under ``blender --python`` and with the ``bpy`` wheel), by
tools/make_readme_figure.py and by the tests::

    import addon_session                      # (examples/ loads it by its path; see solve_camera.py)

    addon_session.isolated_user_dirs()         # bpy wheel only, before ``import bpy``
    with addon_session.AddonSession(zip_path=None, from_repo=False) as session:
        headless = importlib.import_module(session.module.__name__ + ".linepose_addon.headless")

An enabled LinePose extension is used as it is. Otherwise the extension zip (``zip_path``, or built from this
checkout with tools/build_extension.py) is installed through Blender's real path,
``bpy.ops.extensions.package_install_files``: with the wheel into ``user_default`` of the temporary user folder
that :func:`isolated_user_dirs` made, under Blender into a temporary local repository that :meth:`close` removes
again. ``from_repo=True`` (or a failed install) registers the add-on straight from this source tree instead.

This module never imports ``bpy`` at import time: the wheel reads the user folders when ``bpy`` is first imported.
"""

import atexit
import importlib
import importlib.util
import os
import shutil
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
USER_DIR_VARS = (("BLENDER_USER_CONFIG", "config"), ("BLENDER_USER_SCRIPTS", "scripts"),
                 ("BLENDER_USER_EXTENSIONS", "extensions"), ("BLENDER_USER_DATAFILES", "datafiles"))


def in_blender() -> bool:
    """True when run by a Blender executable (``blender --python``), False with the ``bpy`` wheel."""
    return "bpy" in sys.modules and bool(getattr(sys.modules["bpy"].app, "binary_path", ""))


def isolated_user_dirs(prefix: str = "linepose-user-") -> str:
    """Point the wheel's Blender user folders at a new temporary directory (removed at exit) and return it; must
    run before ``import bpy``."""
    user = tempfile.mkdtemp(prefix=prefix)
    atexit.register(shutil.rmtree, user, True)
    os.environ["BLENDER_USER_RESOURCES"] = user
    for var, sub in USER_DIR_VARS:
        os.environ[var] = os.path.join(user, sub)
    return user


def _build_extension():
    """tools/build_extension.py as a module (loaded by its path: tools/ is not a package on sys.path)."""
    name = "linepose_build_extension"
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, os.path.join(ROOT, "tools", "build_extension.py"))
        sys.modules[name] = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(sys.modules[name])
    return sys.modules[name]


def build_zip(output_dir: str | None = None) -> str:
    """Build the extension zip of this checkout into ``output_dir`` (default: a new temporary folder, removed
    again if the build fails); returns its path. RuntimeError if the build fails."""
    build_extension = _build_extension()
    out = output_dir or tempfile.mkdtemp(prefix="linepose-dist-")
    try:
        return build_extension.build(ROOT, out)
    except build_extension.BuildError as exc:
        if output_dir is None:
            shutil.rmtree(out, ignore_errors=True)
        raise RuntimeError(str(exc)) from None


def install_zip(zip_path: str, repo: str = "user_default") -> str:
    """Install and enable the zip into the extension repository ``repo`` through
    ``bpy.ops.extensions.package_install_files``; returns the add-on's module name ``bl_ext.<repo>.linepose``.
    RuntimeError if Blender did not enable it."""
    import bpy

    res = bpy.ops.extensions.package_install_files(filepath=zip_path, repo=repo, enable_on_install=True)
    name = f"bl_ext.{repo}.linepose"
    if res != {'FINISHED'} or name not in bpy.context.preferences.addons:
        raise RuntimeError(f"package_install_files({zip_path}) did not enable {name}")
    return name


def enabled_extension() -> str | None:
    """Module name of an enabled LinePose extension (``bl_ext.<repo>.linepose``), or None."""
    import bpy

    for name in bpy.context.preferences.addons.keys():
        if name.startswith("bl_ext.") and name.endswith(".linepose"):
            return name
    return None


def _zip(zip_path):
    if zip_path:
        if not os.path.isfile(zip_path):
            raise FileNotFoundError(f"extension zip not found: {zip_path}")
        return zip_path
    return build_zip()


class AddonSession:
    """Makes the LinePose add-on available; ``close()`` (or leaving a ``with`` block) undoes a temporary
    repository.

    module: the add-on's top module (``bl_ext.<repo>.linepose``, or ``linepose_source_tree`` from the source
    tree); how: one line saying which of the two it is. FileNotFoundError if ``zip_path`` does not exist;
    ``prog`` prefixes the line printed when the install fails and the source tree is used instead.
    """

    def __init__(self, zip_path=None, from_repo=False, prog="linepose"):
        self.module = None
        self.repo_dir = None
        self.registered = None  # the add-on module this session registered by hand (close() unregisters it)
        self.how = ""
        if not from_repo:
            try:
                self._install(zip_path)
            except RuntimeError as exc:
                print(f"{prog}: could not install the extension zip ({exc}); using the source tree", flush=True)
        if self.module is None:
            self._from_repo()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _install(self, zip_path):
        import bpy

        name = enabled_extension()
        if name:
            self.module, self.how = importlib.import_module(name), f"enabled extension {name}"
            return
        built = zip_path is None
        zip_path = _zip(zip_path)
        try:
            self._install_zip(bpy, zip_path)
        finally:
            if built:
                shutil.rmtree(os.path.dirname(zip_path), ignore_errors=True)

    def _install_zip(self, bpy, zip_path):
        if in_blender():
            self.repo_dir = tempfile.mkdtemp(prefix="linepose_tmp_")
            if bpy.ops.preferences.extension_repo_add(name="LinePose (temporary)", type='LOCAL',
                                                      use_custom_directory=True,
                                                      custom_directory=self.repo_dir) != {'FINISHED'}:
                raise RuntimeError("cannot add a temporary extension repository")
            repo = next(r.module for r in bpy.context.preferences.extensions.repos
                        if os.path.realpath(r.directory) == os.path.realpath(self.repo_dir))
        else:
            repo = "user_default"
        name = install_zip(zip_path, repo)
        self.module, self.how = importlib.import_module(name), f"installed {os.path.basename(zip_path)} as {name}"

    def _from_repo(self):
        name = "linepose_source_tree"
        spec = importlib.util.spec_from_file_location(name, os.path.join(ROOT, "__init__.py"),
                                                      submodule_search_locations=[ROOT])
        mod = importlib.util.module_from_spec(spec)
        sys.modules[name] = mod
        spec.loader.exec_module(mod)
        mod.register()
        self.module = self.registered = mod
        self.how = f"registered from the source tree {ROOT}"

    def close(self):
        """Undo what the session did. An add-on registered by hand is unregistered: the bpy wheels of Blender
        4.2 and 4.5 crash at exit (SIGSEGV) while Python classes or draw handlers are still registered (an
        extension enabled through the preferences is disabled by Blender itself before it shuts down)."""
        if self.registered is not None:
            self.registered.unregister()
            self.registered = None
        if self.repo_dir is None:
            return
        import bpy

        for i, r in enumerate(bpy.context.preferences.extensions.repos):
            if os.path.realpath(r.directory) == os.path.realpath(self.repo_dir):
                bpy.ops.preferences.extension_repo_remove(index=i, remove_files=True)
                break
        shutil.rmtree(self.repo_dir, ignore_errors=True)
