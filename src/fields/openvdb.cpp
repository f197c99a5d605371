/* openvdb: libhaze's one C++ translation unit: OpenVDB files read with libopenvdb, each grid
   converted to a NanoVDB buffer with NanoVDB's OpenToNanoVDB bridge, and small .vdb files
   written from dense blocks (see openvdb.h). No exception leaves this file. */
/* libopenvdb's header-only code logs through log4cplus too (switched off in init), not std::cerr */
#define OPENVDB_USE_LOG4CPLUS 1
#include <openvdb/openvdb.h>
#include <openvdb/io/File.h>
#include <openvdb/tools/LevelSetUtil.h>
#include <openvdb/tools/SignedFloodFill.h>
#include <nanovdb/util/OpenToNanoVDB.h>
#include <log4cplus/logger.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <mutex>
#include <new>
#include <string>
#include <vector>

#include "openvdb.h"
extern "C" {
#include "error.h"
#include "mem.h"
}

struct ovdb_file {
    std::string path;
    openvdb::io::File *file;
    std::vector<ovdb_desc> grids;
};

namespace {

std::once_flag init_once;

/* Registers the grid types; libopenvdb logs warnings (a file with two grids of one name, for
   one) to stderr through log4cplus, and the library never prints: its loggers are off. */
void init() {
    std::call_once(init_once, [] {
        openvdb::initialize();
        log4cplus::Logger::getInstance(LOG4CPLUS_TEXT("openvdb")).setLogLevel(log4cplus::OFF_LOG_LEVEL);
        log4cplus::Logger::getRoot().setLogLevel(log4cplus::OFF_LOG_LEVEL);
    });
}

hz_status fail(hz_error *err, hz_status code, const std::string &path, const std::string &msg) {
    /* libopenvdb's messages may hold newlines and its own prefix; hz_errorf keeps one line */
    hz_errorf(err, code, "%s: %s", path.c_str(), msg.c_str());
    return code;
}

/* The message of a caught exception, with what libopenvdb's exception types prepend. */
std::string what_of(const std::exception &e) {
    std::string m = e.what();
    static const char *const prefixes[] = {"IoError: ", "ValueError: ", "KeyError: ", "TypeError: ",
                                           "RuntimeError: ", "LookupError: ", "IndexError: "};
    for (const char *p : prefixes)
        if (m.compare(0, std::strlen(p), p) == 0) return m.substr(std::strlen(p));
    return m;
}

hz_status from_exception(hz_error *err, const std::string &path, const char *doing) {
    try {
        throw;
    } catch (const std::bad_alloc &) {
        return fail(err, HZ_ERR_NOMEM, path, std::string("out of memory ") + doing);
    } catch (const std::exception &e) {
        return fail(err, HZ_ERR_INVALID, path, std::string("corrupt or truncated OpenVDB file (") + doing + ": " + what_of(e) + ")");
    } catch (...) {
        return fail(err, HZ_ERR_INVALID, path, std::string("corrupt or truncated OpenVDB file (") + doing + ")");
    }
}

void copy_str(char *dst, size_t n, const std::string &s) {
    std::snprintf(dst, n, "%s", s.c_str());
}

std::string codec_name(uint32_t c) {
    std::string s = (c & openvdb::io::COMPRESS_BLOSC) ? "blosc" : (c & openvdb::io::COMPRESS_ZIP) ? "zip" : "none";
    if (c & openvdb::io::COMPRESS_ACTIVE_MASK) s += " + active mask";
    return s;
}

/* "density[1]" -> "density"; names without a [N] suffix unchanged */
std::string base_name(const std::string &n) {
    size_t open = n.rfind('[');
    if (open == std::string::npos || n.empty() || n.back() != ']' || open + 2 > n.size() - 1) return n;
    for (size_t i = open + 1; i + 1 < n.size(); ++i)
        if (n[i] < '0' || n[i] > '9') return n;
    return n.substr(0, open);
}

template <typename GridT>
void put_scalar(GridT &g, const ovdb_wgrid &w) {
    using V = typename GridT::ValueType;
    auto acc = g.getAccessor();
    const size_t nx = (size_t)w.res[0], ny = (size_t)w.res[1];
    for (int k = 0; k < w.res[2]; ++k)
        for (int j = 0; j < w.res[1]; ++j)
            for (int i = 0; i < w.res[0]; ++i) {
                float v = w.values[((size_t)k * ny + (size_t)j) * nx + (size_t)i];
                if (v != w.background) acc.setValueOn(openvdb::Coord(i, j, k), V(v));
            }
    if (w.level_set) {
        openvdb::tools::signedFloodFill(g.tree());
        g.setGridClass(openvdb::GRID_LEVEL_SET);
    } else {
        g.setGridClass(openvdb::GRID_FOG_VOLUME);
    }
}

/* The bridge for one grid type: converting through the typed overload instantiates the
   converter for the four types read, not the base overload's thirteen (compile time and
   memory, under the sanitizers above all). Same defaults, same bytes. */
template <typename GridT>
bool convert(const openvdb::GridBase::Ptr &g, nanovdb::GridHandle<nanovdb::HostBuffer> &h) {
    typename GridT::Ptr t = openvdb::GridBase::grid<GridT>(g);
    if (!t) return false;
    h = nanovdb::openToNanoVDB<nanovdb::HostBuffer, typename GridT::TreeType>(*t);
    return true;
}

openvdb::math::Transform::Ptr transform_of(const double m[12]) {
    /* OpenVDB's matrices act on row vectors (world = ijk · M): the transpose, translation in row 3 */
    openvdb::math::Mat4d M(m[0], m[4], m[8], 0.0, m[1], m[5], m[9], 0.0, m[2], m[6], m[10], 0.0, m[3], m[7], m[11], 1.0);
    return openvdb::math::Transform::createLinearTransform(M);
}

/* bounds-checked little-endian reads of a file at pos; ok turns false at the first failure */
struct layout_reader {
    FILE *fp;
    long long size, pos;
    bool ok;
    bool bytes(void *out, size_t n) {
        if (!ok || pos < 0 || (long long)n > size - pos || std::fseek(fp, pos, SEEK_SET) != 0 ||
            std::fread(out, 1, n, fp) != n) {
            ok = false;
            return false;
        }
        pos += (long long)n;
        return true;
    }
    template <typename T> T num() {
        T v{};
        bytes(&v, sizeof v);
        return v;
    }
    bool skip(long long n) {
        if (!ok || n < 0 || n > size - pos) {
            ok = false;
            return false;
        }
        pos += n;
        return true;
    }
    std::string str() {
        uint32_t n = num<uint32_t>();
        if (!ok || n > size - pos) {
            ok = false;
            return "";
        }
        std::string s(n, '\0');
        bytes(&s[0], n);
        return s;
    }
};

/* libopenvdb reads a truncated file without a word (the missing bytes come back as empty
   nodes), so the layout is checked first from the header: the file version, the file's
   metadata and each grid's descriptor with the byte offsets of its data and its end
   (OpenVDB's Archive::readHeader, MetaMap::read and GridDescriptor::read). Returns "" or
   what is wrong. */
std::string check_layout(const std::string &path) {
    FILE *fp = std::fopen(path.c_str(), "rb");
    if (!fp) return std::string("cannot open: ") + std::strerror(errno);
    long long file_size = 0;
    /* the descriptors lie between the grids: read the header, then seek to each grid's end */
    if (std::fseek(fp, 0, SEEK_END) == 0) file_size = std::ftell(fp);
    std::rewind(fp);
    layout_reader r{fp, file_size, 0, true};
    std::string bad;
    r.skip(8); /* the magic (checked by the caller) */
    uint32_t version = r.num<uint32_t>();
    if (version > 211) r.skip(8); /* library major, minor */
    unsigned char has_offsets = version >= 212 ? r.num<unsigned char>() : 0;
    if (version >= 220 && version < 222) r.skip(1); /* the old file-wide compression flag */
    r.skip(version >= 211 ? 36 : 16);                /* the UUID */
    int32_t nmeta = r.num<int32_t>();
    for (int32_t i = 0; r.ok && i < nmeta; ++i) {
        r.str();
        r.str();
        r.skip(r.num<uint32_t>());
    }
    int32_t ngrids = r.num<int32_t>();
    if (!r.ok || nmeta < 0 || ngrids < 0) {
        bad = "truncated or corrupt header (" + std::to_string(file_size) + " bytes)";
    } else if (has_offsets) {
        for (int32_t i = 0; i < ngrids && bad.empty(); ++i) {
            std::string name = r.str(), type = r.str();
            if (version >= 216) r.str(); /* instance parent */
            long long grid = r.num<long long>(), block = r.num<long long>(), end = r.num<long long>();
            size_t sep = name.find('\x1e');
            if (sep != std::string::npos) name = name.substr(0, sep) + "[" + name.substr(sep + 1) + "]";
            if (!r.ok)
                bad = "truncated: the descriptor of grid " + std::to_string(i + 1) + " of " + std::to_string(ngrids) +
                      " lies past the end of the file (" + std::to_string(file_size) + " bytes)";
            else if (!(grid <= block && block <= end && grid >= r.pos - 24))
                bad = "corrupt descriptor of grid \"" + name + "\" (offsets " + std::to_string(grid) + ", " +
                      std::to_string(block) + ", " + std::to_string(end) + ")";
            else if (end > file_size)
                bad = "truncated: grid \"" + name + "\" ends at byte " + std::to_string(end) + ", the file has " +
                      std::to_string(file_size) + " bytes";
            r.pos = end;
        }
    }
    std::fclose(fp);
    return bad;
}

} // namespace

extern "C" hz_status ovdb_open(const char *path, ovdb_file **out, hz_error *err) {
    *out = nullptr;
    ovdb_file *f = nullptr;
    try {
        init();
        f = new ovdb_file;
        f->path = path;
        f->file = nullptr;
        /* the header first: libopenvdb's own message for a non-VDB file is terse */
        FILE *fp = std::fopen(path, "rb");
        if (!fp) {
            std::string why = std::strerror(errno);
            delete f;
            return fail(err, HZ_ERR_IO, path, "cannot open: " + why);
        }
        unsigned char magic[8] = {0};
        size_t got = std::fread(magic, 1, 8, fp);
        std::fclose(fp);
        if (got < 8 || !(magic[0] == 0x20 && magic[1] == 0x42 && magic[2] == 0x44 && magic[3] == 0x56)) {
            delete f;
            if (got >= 7 && !std::memcmp(magic, "NanoVDB", 7))
                return fail(err, HZ_ERR_INVALID, path, "this is a NanoVDB file, not an OpenVDB one: use type \"nanovdb\"");
            if (got < 8) return fail(err, HZ_ERR_INVALID, path, "truncated: " + std::to_string(got) + " bytes, not an OpenVDB file");
            return fail(err, HZ_ERR_INVALID, path, "not an OpenVDB file (no \" BDV\" magic)");
        }
        std::string layout = check_layout(path);
        if (!layout.empty()) {
            delete f;
            return fail(err, HZ_ERR_INVALID, path, layout);
        }
        f->file = new openvdb::io::File(path);
        f->file->open(/*delayLoad=*/false);
        for (auto it = f->file->beginName(); it != f->file->endName(); ++it) {
            ovdb_desc d;
            std::memset(&d, 0, sizeof d);
            std::string unique = it.gridName();
            copy_str(d.unique, sizeof d.unique, unique);
            copy_str(d.name, sizeof d.name, base_name(unique));
            openvdb::GridBase::ConstPtr meta = f->file->readGridMetadata(unique);
            copy_str(d.type, sizeof d.type, meta->valueType());
            d.cls = (int)meta->getGridClass();
            d.half = meta->saveFloatAsHalf() ? 1 : 0;
            openvdb::StringMetadata::ConstPtr c = meta->getMetadata<openvdb::StringMetadata>("file_compression");
            if (c)
                copy_str(d.codec, sizeof d.codec, c->value());
            else
                copy_str(d.codec, sizeof d.codec, codec_name(f->file->compression()));
            f->grids.push_back(d);
        }
    } catch (...) {
        hz_status st = from_exception(err, path, "reading its header");
        ovdb_close(f);
        return st;
    }
    *out = f;
    return HZ_OK;
}

extern "C" void ovdb_close(ovdb_file *f) {
    if (!f) return;
    try {
        if (f->file) {
            if (f->file->isOpen()) f->file->close();
            delete f->file;
        }
        delete f;
    } catch (...) {
        /* closing an input file does not throw in practice; never let it out */
    }
}

extern "C" int ovdb_count(const ovdb_file *f) { return f ? (int)f->grids.size() : 0; }

extern "C" const ovdb_desc *ovdb_grid_desc(const ovdb_file *f, int i) {
    return f && i >= 0 && i < (int)f->grids.size() ? &f->grids[(size_t)i] : nullptr;
}

extern "C" hz_status ovdb_read_nanovdb(ovdb_file *f, int i, int ls_to_fog, unsigned char **buf, uint64_t *size,
                                       hz_error *err) {
    *buf = nullptr;
    *size = 0;
    const ovdb_desc *d = ovdb_grid_desc(f, i);
    if (!d) return fail(err, HZ_ERR_INTERNAL, f ? f->path : "", "no grid " + std::to_string(i));
    std::string what = std::string("reading grid \"") + d->name + "\"";
    try {
        init();
        openvdb::GridBase::Ptr g = f->file->readGrid(d->unique);
        /* NanoVDB grids carry an affine index-to-world map (the bridge throws on another) */
        if (!g->transform().isLinear())
            return fail(err, HZ_ERR_INVALID, f->path,
                        std::string("grid \"") + d->name +
                            "\" has a frustum transform, not an affine one (resample it to a linear transform first)");
        if (g->getGridClass() == openvdb::GRID_LEVEL_SET) {
            if (!ls_to_fog)
                return fail(err, HZ_ERR_INVALID, f->path, std::string("grid \"") + d->name + "\" is a level set");
            if (auto fg = openvdb::GridBase::grid<openvdb::FloatGrid>(g)) {
                openvdb::tools::sdfToFogVolume(*fg);
            } else if (auto dg = openvdb::GridBase::grid<openvdb::DoubleGrid>(g)) {
                openvdb::tools::sdfToFogVolume(*dg);
            } else {
                return fail(err, HZ_ERR_INVALID, f->path,
                            std::string("grid \"") + d->name + "\" is a level set of " + d->type + " values");
            }
            g->setGridClass(openvdb::GRID_FOG_VOLUME);
        }
        /* an empty tree converts to an empty grid; one with only inactive root tiles would
           make NanoVDB's statistics pass print a warning to stderr */
        if (g->activeVoxelCount() == 0) g->clear();
        /* the defaults nanovdb_convert uses, so the buffer is the one it writes */
        nanovdb::GridHandle<nanovdb::HostBuffer> h;
        if (!(convert<openvdb::FloatGrid>(g, h) || convert<openvdb::DoubleGrid>(g, h) ||
              convert<openvdb::Vec3SGrid>(g, h) || convert<openvdb::Vec3DGrid>(g, h)))
            return fail(err, HZ_ERR_INVALID, f->path,
                        std::string("grid \"") + d->name + "\" holds " + g->valueType() +
                            " values (float, double, vec3s and vec3d grids are read)");
        g.reset();
        unsigned char *p = (unsigned char *)mem_alloc_aligned(32, (size_t)h.size());
        if (!p)
            return fail(err, HZ_ERR_NOMEM, f->path,
                        std::string("out of memory converting grid \"") + d->name + "\" (" + std::to_string(h.size()) + " bytes)");
        std::memcpy(p, h.data(), (size_t)h.size());
        *buf = p;
        *size = h.size();
    } catch (...) {
        return from_exception(err, f->path, what.c_str());
    }
    return HZ_OK;
}

extern "C" hz_status ovdb_write(const char *path, const ovdb_wgrid *grids, int n, hz_error *err) {
    try {
        init();
        openvdb::GridPtrVec out;
        for (int gi = 0; gi < n; ++gi) {
            const ovdb_wgrid &w = grids[gi];
            openvdb::GridBase::Ptr g;
            if (w.type == OVDB_W_DOUBLE) {
                openvdb::DoubleGrid::Ptr d = openvdb::DoubleGrid::create((double)w.background);
                put_scalar(*d, w);
                g = d;
            } else if (w.type == OVDB_W_VEC3S) {
                openvdb::Vec3SGrid::Ptr v = openvdb::Vec3SGrid::create(openvdb::Vec3s(0, 0, 0));
                auto acc = v->getAccessor();
                const size_t nx = (size_t)w.res[0], ny = (size_t)w.res[1];
                for (int k = 0; k < w.res[2]; ++k)
                    for (int j = 0; j < w.res[1]; ++j)
                        for (int i = 0; i < w.res[0]; ++i) {
                            const float *x = w.values + 3 * (((size_t)k * ny + (size_t)j) * nx + (size_t)i);
                            if (x[0] != 0 || x[1] != 0 || x[2] != 0)
                                acc.setValueOn(openvdb::Coord(i, j, k), openvdb::Vec3s(x[0], x[1], x[2]));
                        }
                v->setGridClass(openvdb::GRID_UNKNOWN);
                g = v;
            } else {
                openvdb::FloatGrid::Ptr fg = openvdb::FloatGrid::create(w.background);
                put_scalar(*fg, w);
                fg->setSaveFloatAsHalf(w.type == OVDB_W_HALF);
                g = fg;
            }
            g->setName(w.name ? w.name : "");
            g->setTransform(transform_of(w.map));
            out.push_back(g);
        }
        openvdb::io::File file(path);
        file.write(out);
        file.close();
    } catch (...) {
        return from_exception(err, path, "writing");
    }
    return HZ_OK;
}
