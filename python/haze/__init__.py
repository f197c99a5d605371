"""haze: the haze volume path tracer from Python, through ctypes over libhaze.

    import haze
    scene = haze.Scene({"format": "haze-1", "camera": {...}, "volumes": [...]})
    image = scene.render(spp=16, seed=1, progress=lambda f: print(f"{f:.0%}"))
    rgba = image.pixels()          # numpy (H, W, 4) float32, row 0 at the top
    image.write("cloud.exr")       # or .png

Standard library only; numpy is used for pixels() when it imports. The shared library is
found through the HAZE_LIBRARY environment variable (a path to libhaze.so), else the
repository's build/ folder beside this package, else an installed libhaze (ld.so's search).
docs/python.md is the guide.
"""
import ctypes
import ctypes.util
import json
import os
import threading

__all__ = ["Error", "Scene", "Image", "library_path", "use_library", "version"]

try:  # optional: pixels() returns numpy arrays when it imports
    import numpy as _np
except ImportError:  # pragma: no cover - exercised by the list test
    _np = None


class Error(Exception):
    """A failed haze call: str(e) is haze's one-line message, e.code the status's name
    ("invalid scene", "I/O error", ...)."""

    def __init__(self, message, code=None):
        super().__init__(message)
        self.message = message
        self.code = code


# ------------------------------------------------------------------ the C declarations
# They mirror include/haze/haze.h; every struct that carries a size is checked by the
# library, so a mismatch fails cleanly instead of reading past a struct.

class _Error(ctypes.Structure):
    _fields_ = [("code", ctypes.c_int), ("message", ctypes.c_char * 1024)]


class _Overrides(ctypes.Structure):
    _fields_ = [("size", ctypes.c_size_t), ("spp", ctypes.c_int), ("threads", ctypes.c_int), ("seed", ctypes.c_int64),
                ("width", ctypes.c_int), ("height", ctypes.c_int), ("output", ctypes.c_char_p)]


_MESSAGE_FN = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_int, ctypes.c_int, ctypes.c_char_p)
_PROGRESS_FN = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_uint64, ctypes.c_uint64,
                                ctypes.c_double)


class _ContextDesc(ctypes.Structure):
    _fields_ = [("size", ctypes.c_size_t), ("threads", ctypes.c_int), ("memory_limit", ctypes.c_size_t),
                ("message", _MESSAGE_FN), ("message_user", ctypes.c_void_p)]


class _RenderDesc(ctypes.Structure):
    _fields_ = [("size", ctypes.c_size_t), ("progress", _PROGRESS_FN), ("user", ctypes.c_void_p)]


class _RayCounts(ctypes.Structure):
    _fields_ = [("rays", ctypes.c_uint64), ("segments", ctypes.c_uint64), ("descents", ctypes.c_uint64),
                ("density_evaluations", ctypes.c_uint64), ("free_flight_evaluations", ctypes.c_uint64),
                ("real_collisions", ctypes.c_uint64), ("null_collisions", ctypes.c_uint64),
                ("ratio_tracking_steps", ctypes.c_uint64)]


_HZ_RAY_KINDS = 4  # camera, alpha, shadow, indirect (hz_stats.by_kind)


class _Stats(ctypes.Structure):
    _fields_ = [("size", ctypes.c_size_t), ("camera_rays", ctypes.c_uint64), ("alpha_rays", ctypes.c_uint64),
                ("shadow_rays", ctypes.c_uint64), ("indirect_rays", ctypes.c_uint64),
                ("density_evaluations", ctypes.c_uint64), ("segments", ctypes.c_uint64),
                ("descents", ctypes.c_uint64), ("real_collisions", ctypes.c_uint64),
                ("null_collisions", ctypes.c_uint64), ("ratio_tracking_steps", ctypes.c_uint64),
                ("nonfinite_samples", ctypes.c_uint64), ("build_seconds", ctypes.c_double),
                ("render_seconds", ctypes.c_double), ("render_cpu_seconds", ctypes.c_double),
                ("samples_per_second", ctypes.c_double), ("spp", ctypes.c_int), ("threads", ctypes.c_int),
                ("width", ctypes.c_int), ("height", ctypes.c_int), ("seed", ctypes.c_uint64),
                ("spp_target", ctypes.c_int), ("stopped", ctypes.c_int),
                ("by_kind", _RayCounts * _HZ_RAY_KINDS)]


_HZ_KIND_RENDER = 0  # hz_kind's first value
_HZ_FILM_MEAN = 0

_lib = None
_lib_path = None
_lib_lock = threading.Lock()


def _default_library():
    """HAZE_LIBRARY, else the repository's build/libhaze.so, else the system's libhaze."""
    env = os.environ.get("HAZE_LIBRARY")
    if env:
        return env
    here = os.path.dirname(os.path.abspath(__file__))
    cand = os.path.join(here, "..", "..", "build", "libhaze.so")  # the module at <repo>/python/haze
    if os.path.exists(cand):
        return os.path.normpath(cand)
    return ctypes.util.find_library("haze")


def use_library(path):
    """Uses the libhaze at path (before the first scene; the Blender add-on's preference)."""
    global _lib, _lib_path
    with _lib_lock:
        if _lib is not None and os.path.realpath(path) != os.path.realpath(_lib_path):
            raise Error("haze: libhaze is already loaded from %s; use_library(%s) must come first"
                        % (_lib_path, path))
        _lib_path = path
    _library()


def library_path():
    """The path of the libhaze this module loads (or has loaded)."""
    return _lib_path or _default_library()


def _declare(lib):
    vp, cp, i, sz = ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int, ctypes.c_size_t
    err = ctypes.POINTER(_Error)
    sigs = {
        "hz_version": (cp, []),
        "hz_status_name": (cp, [i]),
        "hz_context_desc_init": (None, [ctypes.POINTER(_ContextDesc)]),
        "hz_context_new": (i, [ctypes.POINTER(_ContextDesc), ctypes.POINTER(vp), err]),
        "hz_context_release": (None, [vp]),
        "hz_context_request_stop": (None, [vp]),
        "hz_context_clear_stop": (None, [vp]),
        "hz_overrides_init": (None, [ctypes.POINTER(_Overrides)]),
        "hz_scene_load_file": (i, [vp, cp, ctypes.POINTER(_Overrides), ctypes.POINTER(vp), err]),
        "hz_scene_load_text": (i, [vp, cp, cp, cp, ctypes.POINTER(_Overrides), ctypes.POINTER(vp), err]),
        "hz_scene_free": (None, [vp]),
        "hz_scene_object": (i, [vp, i, i, ctypes.POINTER(vp), err]),
        "hz_object_release": (None, [vp]),
        "hz_set_int": (i, [vp, cp, ctypes.c_int64]),
        "hz_scene_update": (i, [vp, err]),
        "hz_render_desc_init": (None, [ctypes.POINTER(_RenderDesc)]),
        "hz_scene_render": (i, [vp, ctypes.POINTER(_RenderDesc), ctypes.POINTER(_Stats), err]),
        "hz_write_exr": (i, [vp, cp, err]),
        "hz_write_png": (i, [vp, cp, err]),
        "hz_scene_info_json": (vp, [vp, i]),  # a char * to free() (a void *: ctypes would copy and lose it)
        "hz_scene_warning_count": (i, [vp]),
        "hz_scene_warning": (cp, [vp, i]),
        "hz_film_width": (i, [vp]),
        "hz_film_height": (i, [vp]),
        "hz_film_channel_count": (i, [vp]),
        "hz_film_channel_name": (cp, [vp, i]),
        "hz_film_read": (i, [vp, i, i, i, ctypes.c_void_p, sz, err]),
    }
    for name, (res, args) in sigs.items():
        f = getattr(lib, name)
        f.restype = res
        f.argtypes = args


def _library():
    global _lib, _lib_path
    with _lib_lock:
        if _lib is not None:
            return _lib
        path = _lib_path or _default_library()
        if not path:
            raise Error("haze: libhaze not found: set HAZE_LIBRARY to the path of libhaze.so, or build the "
                        "repository (build/libhaze.so)")
        try:
            lib = ctypes.CDLL(path)  # CDLL releases the GIL during each call: renders run freely
        except OSError as e:
            raise Error("haze: cannot load libhaze %s: %s" % (path, e)) from None
        _declare(lib)
        _lib, _lib_path = lib, path
        return lib


def version():
    """libhaze's version ("0.1.0")."""
    return _library().hz_version().decode()


_libc = ctypes.CDLL(None)
_libc.free.argtypes = [ctypes.c_void_p]
_libc.free.restype = None


def _check(lib, status, err):
    if status != 0:
        msg = err.message.decode("utf-8", "replace") or "haze call failed"
        raise Error(msg, lib.hz_status_name(status).decode())


def _resolution(res):
    if res is None:
        return None
    if isinstance(res, str):
        try:
            w, h = (int(v) for v in res.lower().split("x"))
        except ValueError:
            raise Error("resolution: expected WxH such as 640x360, got %r" % res) from None
    else:
        try:
            w, h = (int(v) for v in res)
        except (TypeError, ValueError):
            raise Error("resolution: expected (width, height), got %r" % (res,)) from None
    if w < 1 or h < 1 or w > 65536 or h > 65536:
        raise Error("resolution: width and height must be 1 to 65536, got %dx%d" % (w, h))
    return w, h


class Scene:
    """A loaded scene: source is a dict (the scene document), JSON text, or a path to a
    scene file. Relative paths in a dict or text are taken from base_dir (default: the
    working folder); messages name the scene `name`. Loading validates the scene and builds
    its aggregates; renders after the first reuse them."""

    def __init__(self, source, base_dir=None, name=None, threads=None, memory_limit=None):
        lib = _library()
        self._lib = lib
        self._scene = None
        self._ctx = None
        self._messages = []
        self._generation = 0  # renders so far: an Image writes only the film it read
        self._render_obj = None

        def on_message(user, level, code, message):
            self._messages.append(message.decode("utf-8", "replace"))

        self._message_fn = _MESSAGE_FN(on_message)  # kept alive as long as the context
        desc = _ContextDesc()
        lib.hz_context_desc_init(ctypes.byref(desc))
        desc.message = self._message_fn
        if threads is not None:
            desc.threads = int(threads)
        if memory_limit is not None:
            desc.memory_limit = int(memory_limit)
        err = _Error()
        ctx = ctypes.c_void_p()
        _check(lib, lib.hz_context_new(ctypes.byref(desc), ctypes.byref(ctx), ctypes.byref(err)), err)
        self._ctx = ctx

        ov = _Overrides()
        lib.hz_overrides_init(ctypes.byref(ov))
        out = ctypes.c_void_p()
        if isinstance(source, dict):
            doc, text = source, json.dumps(source)
            path = None
        elif isinstance(source, (bytes, str)) and (source.lstrip()[:1] in ("{", b"{")):
            text = source.decode() if isinstance(source, bytes) else source
            path = None
            try:
                doc = json.loads(text)
            except ValueError:
                doc = None  # haze reports the syntax error with its line and column
        elif isinstance(source, (str, bytes, os.PathLike)):
            path = os.fsdecode(source)
            text = None
            try:
                with open(path, "rb") as f:
                    doc = json.loads(f.read().decode("utf-8"))
            except (OSError, ValueError, UnicodeDecodeError):
                doc = None  # haze reports it
        else:
            raise Error("haze.Scene: source must be a dict, JSON text or a path, not %s" % type(source).__name__)
        if path is not None:
            st = lib.hz_scene_load_file(ctx, path.encode(), ctypes.byref(ov), ctypes.byref(out), ctypes.byref(err))
        else:
            bd = os.fsencode(base_dir) if base_dir is not None else None
            nm = (name or ("<dict>" if isinstance(source, dict) else "<text>")).encode()
            st = lib.hz_scene_load_text(ctx, text.encode(), bd, nm, ctypes.byref(ov), ctypes.byref(out),
                                        ctypes.byref(err))
        if st != 0:
            lib.hz_scene_free(out)
            self._release_context()
            _check(lib, st, err)
        self._scene = out
        render = doc.get("render", {}) if isinstance(doc, dict) else {}
        render = render if isinstance(render, dict) else {}
        info = self.info()["render"]
        # The render block as loaded: what a render() without that argument uses.
        self._base = {"spp": info["spp"], "width": info["width"], "height": info["height"],
                      "seed": int(render.get("seed", 0)), "threads": int(render.get("threads", 0))}
        self._current = dict(self._base)

    # -------------------------------------------------------------- lifetime
    def _release_context(self):
        if self._ctx:
            self._lib.hz_context_release(self._ctx)
            self._ctx = None

    def close(self):
        """Frees the scene now (it is freed with the object otherwise)."""
        if self._render_obj:
            self._lib.hz_object_release(self._render_obj)
            self._render_obj = None
        if self._scene:
            self._lib.hz_scene_free(self._scene)
            self._scene = None
        self._release_context()

    def __del__(self):
        try:
            self.close()
        except Exception:  # interpreter shutdown
            pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _handle(self):
        if not self._scene:
            raise Error("haze.Scene: the scene was closed")
        return self._scene

    # -------------------------------------------------------------- facts
    def info(self):
        """What `haze info --json` prints for this scene, as a dict."""
        p = self._lib.hz_scene_info_json(self._handle(), 1)
        if not p:
            raise Error("haze: out of memory")
        try:
            return json.loads(ctypes.string_at(p).decode("utf-8"))
        finally:
            _libc.free(p)

    @property
    def warnings(self):
        """The warnings of loading and rendering, one line each."""
        n = self._lib.hz_scene_warning_count(self._handle())
        load = [self._lib.hz_scene_warning(self._scene, i).decode("utf-8", "replace") for i in range(n)]
        return load + [m for m in self._messages if m not in load]

    # -------------------------------------------------------------- rendering
    def _apply(self, wanted):
        lib = self._lib
        changed = {k: v for k, v in wanted.items() if self._current[k] != v}
        if not changed:
            return
        err = _Error()
        if not self._render_obj:
            o = ctypes.c_void_p()
            _check(lib, lib.hz_scene_object(self._scene, _HZ_KIND_RENDER, 0, ctypes.byref(o), ctypes.byref(err)), err)
            self._render_obj = o
        for k, v in changed.items():
            lib.hz_set_int(self._render_obj, k.encode(), int(v))
        _check(lib, lib.hz_scene_update(self._scene, ctypes.byref(err)), err)
        self._current.update(changed)

    def render(self, spp=None, seed=None, threads=None, resolution=None, progress=None):
        """Renders and returns a haze.Image. Arguments left None take the scene's render
        block. progress(fraction) is called about ten times a second from this thread;
        returning False stops the render early (the image then holds fewer samples:
        image.spp, image.stopped). The image depends only on the scene and the seed."""
        lib = self._lib
        s = self._handle()
        wanted = dict(self._base)
        if spp is not None:
            if int(spp) < 1:
                raise Error("spp: must be a positive integer, got %r" % (spp,))
            wanted["spp"] = int(spp)
        if seed is not None:
            if not 0 <= int(seed) <= 2 ** 63 - 1:
                raise Error("seed: must be 0 to 9223372036854775807, got %r" % (seed,))
            wanted["seed"] = int(seed)
        if threads is not None:
            if not 0 <= int(threads) <= 4096:
                raise Error("threads: must be 0 (all cores) to 4096, got %r" % (threads,))
            wanted["threads"] = int(threads)
        res = _resolution(resolution)
        if res:
            wanted["width"], wanted["height"] = res
        self._apply(wanted)

        raised = []

        def on_progress(user, done, total, seconds):
            try:
                if progress is not None and progress(done / total if total else 1.0) is False:
                    return 1
                return 0
            except BaseException as e:  # KeyboardInterrupt included: stop, raise after
                raised.append(e)
                return 1

        fn = _PROGRESS_FN(on_progress)
        desc = _RenderDesc()
        lib.hz_render_desc_init(ctypes.byref(desc))
        desc.progress = fn
        stats = _Stats()
        stats.size = ctypes.sizeof(_Stats)
        err = _Error()
        self._messages.clear()
        st = lib.hz_scene_render(s, ctypes.byref(desc), ctypes.byref(stats), ctypes.byref(err))
        self._generation += 1
        if raised:
            raise raised[0]
        _check(lib, st, err)
        return Image(self, stats)


class Image:
    """A rendered image: width, height, channels (R, G, B, A, then the AOVs as the EXR
    names them: albedo.R, depth.Z, ...), spp (samples each pixel reached), stopped, stats.
    The pixels are copied from the film when the render ends."""

    def __init__(self, scene, stats):
        lib = scene._lib
        s = scene._scene
        self._scene = scene
        self._generation = scene._generation
        self.width = lib.hz_film_width(s)
        self.height = lib.hz_film_height(s)
        n = lib.hz_film_channel_count(s)
        self.channels = [lib.hz_film_channel_name(s, c).decode() for c in range(n)]
        self.spp = stats.spp
        self.stopped = bool(stats.stopped)
        self.stats = {name: getattr(stats, name) for name, _ in _Stats._fields_ if name not in ("size", "by_kind")}
        self.stats["by_kind"] = [{name: getattr(k, name) for name, _ in _RayCounts._fields_} for k in stats.by_kind]
        self._data = (ctypes.c_float * (self.width * self.height * n))()
        err = _Error()
        _check(lib, lib.hz_film_read(s, 0, n, _HZ_FILM_MEAN, self._data, 0, ctypes.byref(err)), err)

    def _select(self, channels):
        """Channel indices: a list of names; or a string that is a channel's or a layer's
        name ("depth.Z", "albedo"); or letters naming R, G, B and A ("RGBA", "RGB", "A")."""
        if isinstance(channels, str):
            if channels in self.channels:
                names = [channels]
            elif any(c.startswith(channels + ".") for c in self.channels):
                names = [c for c in self.channels if c.startswith(channels + ".")]
            elif channels and set(channels) <= {"R", "G", "B", "A"}:
                names = list(channels)
            else:
                names = [channels]
        else:
            names = list(channels)
        idx = []
        for nm in names:
            if nm not in self.channels:
                raise Error("pixels: no channel %r (channels: %s)" % (nm, ", ".join(self.channels)))
            idx.append(self.channels.index(nm))
        return idx

    def pixels(self, channels="RGBA", numpy=None):
        """The chosen channels of every pixel, row 0 at the top: a numpy array (height,
        width, channels) of float32 when numpy imports (numpy=False: always the list), else
        a flat list of floats, rows top to bottom, pixels left to right, channels
        interleaved."""
        idx = self._select(channels)
        n = len(self.channels)
        use_np = _np is not None if numpy is None else bool(numpy)
        if use_np:
            if _np is None:
                raise Error("pixels: numpy is not installed")
            a = _np.frombuffer(self._data, dtype=_np.float32).reshape(self.height, self.width, n)
            return _np.ascontiguousarray(a[:, :, idx])
        data = self._data
        if idx == list(range(n)):
            return list(data)
        out = []
        for p in range(0, self.width * self.height * n, n):
            out.extend(data[p + i] for i in idx)
        return out

    def write(self, path):
        """Writes the image as the CLI does: EXR (every channel, haze's metadata), or an
        sRGB 8-bit PNG when path ends in .png. Written from the scene's film, so it must
        come before the scene's next render."""
        sc = self._scene
        if sc._generation != self._generation or not sc._scene:
            raise Error("%s: cannot write an image after its scene has rendered again or closed: write it "
                        "before the next render" % os.fspath(path))
        err = _Error()
        p = os.fsencode(path)
        fn = sc._lib.hz_write_png if p.lower().endswith(b".png") else sc._lib.hz_write_exr
        _check(sc._lib, fn(sc._scene, p, ctypes.byref(err)), err)

    def __repr__(self):
        return "<haze.Image %dx%d, %d spp%s, channels %s>" % (self.width, self.height, self.spp,
                                                              " (stopped)" if self.stopped else "",
                                                              " ".join(self.channels))
