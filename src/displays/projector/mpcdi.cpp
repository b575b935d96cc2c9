#include "displays/projector/mpcdi.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>

#include <expat.h>
#include <fmt/format.h>
#include <minizip/unzip.h>
#include <minizip/zip.h>

#include "core/error.h"
#include "core/image_io.h"
#include "core/limits.h"
#include "displays/projector/photometric.h"
#include "displays/projector/structured_light.h"

namespace compdisp::projector {

namespace fs = std::filesystem;

namespace {

constexpr int kMaxXmlDepth = 32;
constexpr std::size_t kMaxXmlElements = 100000;
constexpr std::size_t kMaxRegions = 16;       // the family's projector limit
constexpr std::size_t kMaxArchiveEntries = 1024;

// ---- XML: a small tree built with expat -------------------------------------

struct XmlNode {
    std::string name, path, text;
    std::vector<std::pair<std::string, std::string>> attributes;
    std::vector<std::unique_ptr<XmlNode>> children;

    const std::string* attribute(const std::string& key) const {
        for (const auto& [k, v] : attributes)
            if (k == key) return &v;
        return nullptr;
    }
    const XmlNode* child(const std::string& n) const {
        for (const auto& c : children)
            if (c->name == n) return c.get();
        return nullptr;
    }
    std::vector<const XmlNode*> all(const std::string& n) const {
        std::vector<const XmlNode*> out;
        for (const auto& c : children)
            if (c->name == n) out.push_back(c.get());
        return out;
    }
};

struct XmlBuilder {
    std::unique_ptr<XmlNode> root;
    std::vector<XmlNode*> stack;
    std::size_t elements = 0;
    std::string error;  // set by a handler; the parser is stopped (no exception crosses expat)
    XML_Parser parser = nullptr;
};

void XMLCALL on_start(void* data, const XML_Char* name, const XML_Char** attrs) {
    auto* b = static_cast<XmlBuilder*>(data);
    if (!b->error.empty()) return;
    if (int(b->stack.size()) >= kMaxXmlDepth || ++b->elements > kMaxXmlElements) {
        b->error = b->stack.size() >= kMaxXmlDepth ? fmt::format("elements nested deeper than {}", kMaxXmlDepth)
                                                   : fmt::format("more than {} elements", kMaxXmlElements);
        XML_StopParser(b->parser, XML_FALSE);
        return;
    }
    auto node = std::make_unique<XmlNode>();
    node->name = name;
    for (int i = 0; attrs[i]; i += 2) node->attributes.emplace_back(attrs[i], attrs[i + 1]);
    XmlNode* raw = node.get();
    if (b->stack.empty()) {
        node->path = "/" + node->name;
        b->root = std::move(node);
    } else {
        XmlNode* parent = b->stack.back();
        const std::size_t same = parent->all(raw->name).size();
        node->path = parent->path + "/" + raw->name + (same > 0 ? fmt::format("[{}]", same + 1) : "");
        parent->children.push_back(std::move(node));
    }
    b->stack.push_back(raw);
}

void XMLCALL on_end(void* data, const XML_Char*) {
    auto* b = static_cast<XmlBuilder*>(data);
    if (!b->stack.empty()) b->stack.pop_back();
}

void XMLCALL on_text(void* data, const XML_Char* s, int len) {
    auto* b = static_cast<XmlBuilder*>(data);
    if (!b->stack.empty()) b->stack.back()->text.append(s, std::size_t(len));
}

std::unique_ptr<XmlNode> parse_xml(const std::string& text, const std::string& file) {
    XmlBuilder b;
    std::unique_ptr<std::remove_pointer_t<XML_Parser>, decltype(&XML_ParserFree)> parser(XML_ParserCreate(nullptr),
                                                                                         &XML_ParserFree);
    if (!parser) throw std::bad_alloc();
    b.parser = parser.get();
    XML_SetUserData(b.parser, &b);
    XML_SetElementHandler(b.parser, on_start, on_end);
    XML_SetCharacterDataHandler(b.parser, on_text);
    if (text.size() > std::size_t(std::numeric_limits<int>::max()))
        throw_user_error(file, "size", "at most 2147483647 bytes", fmt::format("{} bytes", text.size()), "XML too large");
    const XML_Status st = XML_Parse(b.parser, text.data(), int(text.size()), XML_TRUE);
    if (!b.error.empty())
        throw_user_error(file, fmt::format("line {}", XML_GetCurrentLineNumber(b.parser)),
                         fmt::format("at most {} levels and {} elements", kMaxXmlDepth, kMaxXmlElements), b.error,
                         "XML too large");
    if (st != XML_STATUS_OK || !b.root)
        throw_user_error(file, fmt::format("line {}", XML_GetCurrentLineNumber(b.parser)), "well-formed XML",
                         XML_ErrorString(XML_GetErrorCode(b.parser)), "malformed XML");
    return std::move(b.root);
}

std::string trimmed(const std::string& s) {
    const auto a = s.find_first_not_of(" \t\r\n"), z = s.find_last_not_of(" \t\r\n");
    return a == std::string::npos ? "" : s.substr(a, z - a + 1);
}

// Typed reads of attributes and element text, each error naming the XML path.
struct XmlReader {
    std::string file;

    [[noreturn]] void fail(const std::string& where, const std::string& allowed, const std::string& found,
                           const std::string& problem) const {
        throw_user_error(file, where, allowed, found, problem);
    }
    const XmlNode& require_child(const XmlNode& n, const std::string& name) const {
        const XmlNode* c = n.child(name);
        if (!c) fail(n.path + "/" + name, "an element <" + name + ">", "nothing", "missing element");
        return *c;
    }
    std::string require_attribute(const XmlNode& n, const std::string& key) const {
        const std::string* v = n.attribute(key);
        if (!v) fail(n.path + "@" + key, "an attribute " + key, "nothing", "missing attribute");
        return *v;
    }
    double number(const std::string& where, const std::string& text, double lo, double hi) const {
        const std::string t = trimmed(text);
        const std::string allowed = fmt::format("a number in [{}, {}]", lo, hi);
        double v = 0;
        std::size_t used = 0;
        try {
            v = std::stod(t, &used);
        } catch (const std::exception&) {
            used = 0;
        }
        if (t.empty() || used != t.size() || !std::isfinite(v)) fail(where, allowed, "\"" + t + "\"", "not a number");
        if (!(v >= lo && v <= hi)) fail(where, allowed, fmt::format("{}", v), "value out of range");
        return v;
    }
    double attribute_number(const XmlNode& n, const std::string& key, double lo, double hi) const {
        return number(n.path + "@" + key, require_attribute(n, key), lo, hi);
    }
    int attribute_integer(const XmlNode& n, const std::string& key, int lo, int hi) const {
        const double v = attribute_number(n, key, lo, hi);
        if (v != std::floor(v)) fail(n.path + "@" + key, fmt::format("an integer in [{}, {}]", lo, hi), fmt::format("{}", v), "not an integer");
        return int(v);
    }
    double text_number(const XmlNode& n, const std::string& name, double lo, double hi, double fallback) const {
        const XmlNode* c = n.child(name);
        return c ? number(c->path, c->text, lo, hi) : fallback;
    }
};

std::string xml_escaped(const std::string& s) {
    std::string out;
    for (char c : s) {
        switch (c) {
            case '&': out += "&amp;"; break;
            case '<': out += "&lt;"; break;
            case '>': out += "&gt;"; break;
            case '"': out += "&quot;"; break;
            default: out += c;
        }
    }
    return out;
}

// ---- zip archives in memory (minizip with memory I/O callbacks) -------------

struct MemoryFile {
    std::string* data = nullptr;
    const std::string* input = nullptr;  // read-only archives
    std::size_t pos = 0;
    const std::string& bytes() const { return input ? *input : *data; }
};

voidpf ZCALLBACK mem_open(voidpf opaque, const char*, int) { return opaque; }
uLong ZCALLBACK mem_read(voidpf, voidpf stream, void* buf, uLong size) {
    auto* f = static_cast<MemoryFile*>(stream);
    const std::string& b = f->bytes();
    const std::size_t n = std::min<std::size_t>(size, f->pos < b.size() ? b.size() - f->pos : 0);
    if (n > 0) std::memcpy(buf, b.data() + f->pos, n);
    f->pos += n;
    return uLong(n);
}
uLong ZCALLBACK mem_write(voidpf, voidpf stream, const void* buf, uLong size) {
    auto* f = static_cast<MemoryFile*>(stream);
    if (!f->data) return 0;
    if (f->pos + size > f->data->size()) f->data->resize(f->pos + size);
    std::memcpy(f->data->data() + f->pos, buf, size);
    f->pos += size;
    return size;
}
long ZCALLBACK mem_tell(voidpf, voidpf stream) { return long(static_cast<MemoryFile*>(stream)->pos); }
long ZCALLBACK mem_seek(voidpf, voidpf stream, uLong offset, int origin) {
    auto* f = static_cast<MemoryFile*>(stream);
    const std::size_t size = f->bytes().size();
    std::size_t base = 0;
    if (origin == ZLIB_FILEFUNC_SEEK_CUR) base = f->pos;
    else if (origin == ZLIB_FILEFUNC_SEEK_END) base = size;
    if (base + offset > size && !f->data) return -1;
    f->pos = base + offset;
    return 0;
}
int ZCALLBACK mem_close(voidpf, voidpf) { return 0; }
int ZCALLBACK mem_error(voidpf, voidpf) { return 0; }

zlib_filefunc_def memory_functions(MemoryFile* f) {
    zlib_filefunc_def d{};
    d.zopen_file = mem_open;
    d.zread_file = mem_read;
    d.zwrite_file = mem_write;
    d.ztell_file = mem_tell;
    d.zseek_file = mem_seek;
    d.zclose_file = mem_close;
    d.zerror_file = mem_error;
    d.opaque = f;
    return d;
}

// ---- PFM --------------------------------------------------------------------

// The next whitespace-separated token of a PFM header, from `pos`.
std::string header_token(const std::string& b, std::size_t& pos) {
    while (pos < b.size() && std::isspace(static_cast<unsigned char>(b[pos]))) ++pos;
    const std::size_t start = pos;
    while (pos < b.size() && !std::isspace(static_cast<unsigned char>(b[pos])) && pos - start < 32) ++pos;
    return b.substr(start, pos - start);
}

// ---- the 2D profile ----------------------------------------------------------

// Grid nodes: one every 16 projector pixels, plus the far edge.
int grid_nodes(int pixels) { return (pixels + 15) / 16 + 1; }

std::string warp_name(const MpcdiRegion& r) { return r.id + "_warp.pfm"; }
std::string alpha_name(const MpcdiRegion& r) { return r.id + "_alpha.png"; }

// A file named by a <path>: relative, inside the folder or archive.
std::string checked_path(const XmlReader& x, const XmlNode& file_element) {
    const XmlNode& p = x.require_child(file_element, "path");
    const std::string name = trimmed(p.text);
    const fs::path rel(name);
    bool ok = !name.empty() && rel.is_relative();
    for (const auto& part : rel) ok = ok && part != "..";
    if (!ok) x.fail(p.path, "a relative file name inside the MPCDI folder or archive", "\"" + name + "\"", "bad file path");
    return name;
}

CodeImage read_map(const XmlReader& x, const XmlNode& element, const MpcdiReadFn& read, const std::string& source,
                   const MpcdiRegion& r) {
    const std::string name = checked_path(x, element);
    const std::string file = source + "/" + name;
    const CodeImage img = decode_image_bytes(read(name), file);
    if (img.width() != r.width || img.height() != r.height)
        throw_user_error(file, element.path, fmt::format("{}x{} (the region's xResolution x yResolution)", r.width, r.height),
                         fmt::format("{}x{}", img.width(), img.height()), "map of the wrong size");
    const double depth = x.text_number(element, "componentDepth", 1, 4, 1);
    if (depth != 1 && depth != 3)
        x.fail(element.path + "/componentDepth", "1 or 3", fmt::format("{}", depth), "unsupported component depth");
    // Channel 0 (grey, or red of an RGB map).
    CodeImage grey(img.width(), img.height(), 1, 8);
    for (std::size_t q = 0; q < grey.value_count(); ++q) grey.data()[q] = img.data()[q * std::size_t(img.channels())];
    return grey;
}

}  // namespace

std::string encode_pfm(int width, int height, const std::vector<float>& rgb) {
    CD_ASSERT(rgb.size() == std::size_t(width) * std::size_t(height) * 3);
    std::string out = fmt::format("PF\n{} {}\n-1.0\n", width, height);
    const std::size_t row = std::size_t(width) * 3;
    // Rows bottom to top, little-endian floats (the negative scale says so).
    for (int y = height - 1; y >= 0; --y)
        for (std::size_t i = 0; i < row; ++i) {
            std::uint32_t u;
            const float v = rgb[std::size_t(y) * row + i];
            std::memcpy(&u, &v, 4);
            if constexpr (std::endian::native == std::endian::big) u = __builtin_bswap32(u);
            out.append(reinterpret_cast<const char*>(&u), 4);
        }
    return out;
}

Pfm decode_pfm(const std::string& b, const std::string& name) {
    std::size_t pos = 0;
    const std::string magic = header_token(b, pos);
    if (magic != "PF" && magic != "Pf")
        throw_user_error(name, "header", "\"PF\" (3 channels) or \"Pf\" (1 channel)", "\"" + magic.substr(0, 8) + "\"",
                         "not a PFM file");
    Pfm p;
    p.channels = magic == "PF" ? 3 : 1;
    const std::string ws = header_token(b, pos), hs = header_token(b, pos), ss = header_token(b, pos);
    auto integer = [&](const std::string& t, const char* what) {
        long long v = -1;
        std::size_t used = 0;
        try {
            v = std::stoll(t, &used);
        } catch (const std::exception&) {
            used = 0;
        }
        if (t.empty() || used != t.size() || v < 1 || v > (1 << 24))
            throw_user_error(name, std::string("header ") + what, "an integer from 1 to 16777216", "\"" + t.substr(0, 16) + "\"",
                             "bad PFM header");
        return int(v);
    };
    p.width = integer(ws, "width");
    p.height = integer(hs, "height");
    double scale = 0;
    std::size_t used = 0;
    try {
        scale = std::stod(ss, &used);
    } catch (const std::exception&) {
        used = 0;
    }
    if (ss.empty() || used != ss.size() || !std::isfinite(scale) || scale == 0)
        throw_user_error(name, "header scale", "a non-zero number (negative: little-endian)", "\"" + ss.substr(0, 16) + "\"",
                         "bad PFM header");
    // Exactly one whitespace character ends the header.
    if (pos >= b.size()) throw_user_error(name, "data", "the header then the float data", "no data", "truncated PFM");
    ++pos;
    const std::uint64_t values = std::uint64_t(p.width) * std::uint64_t(p.height) * std::uint64_t(p.channels);
    require_within_limit(Limit::image_values, values, name, "PFM width x height x channels");
    if (b.size() - pos != values * 4)
        throw_user_error(name, "data", fmt::format("{} bytes ({}x{}x{} floats)", values * 4, p.width, p.height, p.channels),
                         fmt::format("{} bytes", b.size() - pos), "PFM data of the wrong length");
    const bool little = scale < 0;
    const bool swap = little != (std::endian::native == std::endian::little);
    p.values.resize(std::size_t(values));
    const std::size_t row = std::size_t(p.width) * std::size_t(p.channels);
    for (int y = 0; y < p.height; ++y)
        for (std::size_t i = 0; i < row; ++i) {
            std::uint32_t u;
            std::memcpy(&u, b.data() + pos + (std::size_t(y) * row + i) * 4, 4);
            if (swap) u = __builtin_bswap32(u);
            float v;
            std::memcpy(&v, &u, 4);
            // File rows run bottom to top.
            p.values[std::size_t(p.height - 1 - y) * row + i] = v;
        }
    return p;
}

std::string zip_archive(const MpcdiFiles& files) {
    std::string bytes;
    MemoryFile mf{&bytes, nullptr, 0};
    zlib_filefunc_def io = memory_functions(&mf);
    zipFile z = zipOpen2("memory.mpcdi", APPEND_STATUS_CREATE, nullptr, &io);
    CD_ASSERT(z != nullptr, "minizip cannot open an archive in memory");
    for (const auto& [name, data] : files) {
        zip_fileinfo info{};
        int rc = zipOpenNewFileInZip(z, name.c_str(), &info, nullptr, 0, nullptr, 0, nullptr, Z_DEFLATED, Z_DEFAULT_COMPRESSION);
        if (rc == ZIP_OK) rc = zipWriteInFileInZip(z, data.data(), unsigned(data.size()));
        if (rc == ZIP_OK) rc = zipCloseFileInZip(z);
        CD_ASSERT(rc == ZIP_OK, "minizip: {} while adding {}", rc, name);
    }
    CD_ASSERT(zipClose(z, nullptr) == ZIP_OK);
    return bytes;
}

MpcdiFiles unzip_archive(const std::string& bytes, const std::string& source) {
    MemoryFile mf{nullptr, &bytes, 0};
    zlib_filefunc_def io = memory_functions(&mf);
    unzFile z = unzOpen2("memory.mpcdi", &io);
    if (!z) throw_user_error(source, "archive", "a zip archive (.mpcdi)", fmt::format("{} bytes", bytes.size()), "not a zip archive");
    std::unique_ptr<void, int (*)(unzFile)> guard(z, &unzClose);
    MpcdiFiles files;
    std::uint64_t total = 0;
    int rc = unzGoToFirstFile(z);
    while (rc == UNZ_OK) {
        if (files.size() >= kMaxArchiveEntries)
            throw_user_error(source, "archive", fmt::format("at most {} entries", kMaxArchiveEntries), "more", "too many archive entries");
        unz_file_info info{};
        char name[512];
        if (unzGetCurrentFileInfo(z, &info, name, sizeof name, nullptr, 0, nullptr, 0) != UNZ_OK)
            throw_user_error(source, "archive", "a readable zip directory", "a damaged entry", "damaged zip archive");
        std::string entry(name, strnlen(name, sizeof name));
        if (entry.rfind("./", 0) == 0) entry = entry.substr(2);
        if (!entry.empty() && entry.back() != '/') {
            // The claimed size is checked before anything is allocated for it, and the read
            // stops one byte past it: a damaged header may claim less than it holds.
            require_within_limit(Limit::text_bytes, info.uncompressed_size, source + ":" + entry, "archive entry size");
            total += info.uncompressed_size;
            require_within_limit(Limit::text_bytes, total, source, "archive's total uncompressed size");
            if (unzOpenCurrentFile(z) != UNZ_OK)
                throw_user_error(source + ":" + entry, "archive", "a deflated or stored entry", "cannot open", "damaged zip archive");
            std::string data(std::size_t(info.uncompressed_size), '\0');
            std::size_t used = 0;
            char probe;
            int n = 0;
            while (used < data.size() && (n = unzReadCurrentFile(z, data.data() + used, unsigned(data.size() - used))) > 0)
                used += std::size_t(n);
            const bool longer = n >= 0 && unzReadCurrentFile(z, &probe, 1) > 0;
            const int close = unzCloseCurrentFile(z);
            if (n < 0 || used != data.size() || longer || close != UNZ_OK)
                throw_user_error(source + ":" + entry, "archive", fmt::format("{} bytes, CRC matching", data.size()),
                                 fmt::format("{} bytes read, status {}", used, n < 0 ? n : close), "damaged zip archive");
            files[entry] = std::move(data);
        }
        rc = unzGoToNextFile(z);
    }
    if (rc != UNZ_END_OF_LIST_OF_FILE)
        throw_user_error(source, "archive", "a readable zip directory", fmt::format("status {}", rc), "damaged zip archive");
    return files;
}

MpcdiFiles encode_mpcdi(const Mpcdi& m) {
    MpcdiFiles files;
    std::string xml = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
    xml += "<!-- written by compdisp (projector family): the 2D-media profile, one region per projector -->\n";
    xml += "<MPCDI profile=\"2d\" geometry=\"1\" version=\"2.0\">\n  <display>\n";
    xml += fmt::format("    <buffer id=\"canvas\" xResolution=\"{}\" yResolution=\"{}\">\n", m.buffer_width, m.buffer_height);
    for (const MpcdiRegion& r : m.regions)
        xml += fmt::format("      <region id=\"{}\" x=\"{:.9g}\" y=\"{:.9g}\" xsize=\"{:.9g}\" ysize=\"{:.9g}\" "
                           "xResolution=\"{}\" yResolution=\"{}\"/>\n",
                           xml_escaped(r.id), r.x, r.y, r.xsize, r.ysize, r.width, r.height);
    xml += "    </buffer>\n  </display>\n  <files>\n";
    for (const MpcdiRegion& r : m.regions) {
        xml += fmt::format("    <fileset region=\"{}\">\n", xml_escaped(r.id));
        xml += fmt::format("      <geometryWarpFile>\n        <path>{}</path>\n        <interpolation>linear</interpolation>\n"
                           "      </geometryWarpFile>\n",
                           xml_escaped(warp_name(r)));
        std::vector<float> rgb(std::size_t(r.grid_width) * std::size_t(r.grid_height) * 3, 0.0f);
        for (std::size_t k = 0; k < rgb.size() / 3; ++k) rgb[3 * k] = r.warp[2 * k], rgb[3 * k + 1] = r.warp[2 * k + 1];
        files[warp_name(r)] = encode_pfm(r.grid_width, r.grid_height, rgb);
        if (!(r.alpha.value_count() == 0)) {
            xml += fmt::format("      <alphaMap>\n        <path>{}</path>\n        <componentDepth>1</componentDepth>\n"
                               "        <bitDepth>8</bitDepth>\n        <gammaEmbedded>{:.9g}</gammaEmbedded>\n      </alphaMap>\n",
                               xml_escaped(alpha_name(r)), r.alpha_gamma);
            files[alpha_name(r)] = encode_png_bytes(r.alpha);
        }
        xml += "    </fileset>\n";
    }
    xml += "  </files>\n</MPCDI>\n";
    files["mpcdi.xml"] = xml;
    return files;
}

Mpcdi parse_mpcdi(const MpcdiReadFn& read, const std::string& source) {
    const XmlReader x{source + "/mpcdi.xml"};
    const auto root = parse_xml(read("mpcdi.xml"), x.file);
    if (root->name != "MPCDI") x.fail("/" + root->name, "the root element <MPCDI>", "<" + root->name + ">", "not an MPCDI file");
    const std::string profile = x.require_attribute(*root, "profile");
    if (profile != "2d")
        x.fail("/MPCDI@profile", "\"2d\" (the 2D-media profile; \"3d\", \"a3\" and \"sl\" are not supported)",
               "\"" + profile + "\"", "unsupported profile");
    // The level: geometry="1" (or level="1"); 2 adds per-pixel warps, read the same way.
    const std::string* level = root->attribute("geometry") ? root->attribute("geometry") : root->attribute("level");
    if (level) {
        const double v = x.number("/MPCDI@geometry", *level, 1, 4);
        if (v != 1 && v != 2) x.fail("/MPCDI@geometry", "1 or 2", fmt::format("{}", v), "unsupported level");
    }
    const XmlNode& display = x.require_child(*root, "display");
    const auto buffers = display.all("buffer");
    if (buffers.size() != 1)
        x.fail(display.path + "/buffer", "exactly one <buffer>", fmt::format("{}", buffers.size()), "unsupported buffer count");
    const XmlNode& buffer = *buffers[0];
    Mpcdi m;
    m.buffer_width = x.attribute_integer(buffer, "xResolution", 1, 65536);
    m.buffer_height = x.attribute_integer(buffer, "yResolution", 1, 65536);
    const auto regions = buffer.all("region");
    if (regions.empty() || regions.size() > kMaxRegions)
        x.fail(buffer.path + "/region", fmt::format("1 to {} regions", kMaxRegions), fmt::format("{}", regions.size()),
               "unsupported region count");
    const XmlNode& files = x.require_child(*root, "files");
    for (const XmlNode* rn : regions) {
        MpcdiRegion r;
        r.id = x.require_attribute(*rn, "id");
        for (const auto& other : m.regions)
            if (other.id == r.id) x.fail(rn->path + "@id", "a unique region id", "\"" + r.id + "\"", "duplicate region id");
        r.x = x.attribute_number(*rn, "x", 0, 1);
        r.y = x.attribute_number(*rn, "y", 0, 1);
        r.xsize = x.attribute_number(*rn, "xsize", 1e-6, 1);
        r.ysize = x.attribute_number(*rn, "ysize", 1e-6, 1);
        if (r.x + r.xsize > 1 + 1e-6) x.fail(rn->path + "@xsize", fmt::format("x + xsize <= 1 (at most {:.6g})", 1 - r.x), fmt::format("{}", r.xsize), "region outside the buffer");
        if (r.y + r.ysize > 1 + 1e-6) x.fail(rn->path + "@ysize", fmt::format("y + ysize <= 1 (at most {:.6g})", 1 - r.y), fmt::format("{}", r.ysize), "region outside the buffer");
        r.width = x.attribute_integer(*rn, "xResolution", 1, 16384);
        r.height = x.attribute_integer(*rn, "yResolution", 1, 16384);
        // Its blend map (and the imported RGB map) is allocated at this size.
        require_within_limit(Limit::image_values, std::uint64_t(r.width) * std::uint64_t(r.height) * 3, x.file,
                             rn->path + " xResolution x yResolution x 3");
        const XmlNode* set = nullptr;
        for (const XmlNode* f : files.all("fileset"))
            if (const std::string* id = f->attribute("region"); id && *id == r.id) set = f;
        if (!set) x.fail(files.path + "/fileset", "a <fileset region=\"" + r.id + "\">", "none", "missing fileset");
        const XmlNode& warp = x.require_child(*set, "geometryWarpFile");
        if (const XmlNode* interp = warp.child("interpolation"); interp && trimmed(interp->text) != "linear")
            x.fail(interp->path, "linear", "\"" + trimmed(interp->text) + "\"", "unsupported interpolation");
        const std::string wname = checked_path(x, warp);
        const std::string wfile = source + "/" + wname;
        const Pfm pfm = decode_pfm(read(wname), wfile);
        if (pfm.channels != 3)
            throw_user_error(wfile, warp.path, "a 3-channel PFM (\"PF\": x, y, unused)", fmt::format("{} channel", pfm.channels),
                             "warp of the wrong channel count");
        if (pfm.width < 2 || pfm.height < 2 || pfm.width > r.width + 1 || pfm.height > r.height + 1)
            throw_user_error(wfile, warp.path,
                             fmt::format("a grid of 2x2 to {}x{} nodes (the region's resolution + 1)", r.width + 1, r.height + 1),
                             fmt::format("{}x{}", pfm.width, pfm.height), "warp grid of the wrong size");
        r.grid_width = pfm.width, r.grid_height = pfm.height;
        r.warp.resize(std::size_t(pfm.width) * std::size_t(pfm.height) * 2);
        for (std::size_t k = 0; k < r.warp.size() / 2; ++k) {
            const float u = pfm.values[3 * k], v = pfm.values[3 * k + 1];
            // Finite, and within a region's width of it: a warp far off its
            // region is a damaged file (and would make the fit meaningless).
            if (!std::isfinite(u) || !std::isfinite(v) || std::abs(u) > 1e3f || std::abs(v) > 1e3f)
                throw_user_error(wfile, fmt::format("node ({}, {})", k % std::size_t(pfm.width), k / std::size_t(pfm.width)),
                                 "finite coordinates within [-1000, 1000] (1 = the region's extent)",
                                 fmt::format("({}, {})", u, v), "bad warp value");
            r.warp[2 * k] = u, r.warp[2 * k + 1] = v;
        }
        if (const XmlNode* alpha = set->child("alphaMap")) {
            r.alpha = read_map(x, *alpha, read, source, r);
            r.alpha_gamma = x.text_number(*alpha, "gammaEmbedded", 0.1, 10, 1.0);
        }
        if (const XmlNode* beta = set->child("betaMap")) r.beta = read_map(x, *beta, read, source, r);
        m.regions.push_back(std::move(r));
    }
    return m;
}

Mpcdi read_mpcdi(const fs::path& path) {
    std::error_code ec;
    if (fs::is_directory(path, ec)) {
        const std::string source = path.string();
        return parse_mpcdi([&](const std::string& name) { return read_text_file(path / name); }, source);
    }
    const MpcdiFiles files = unzip_archive(read_text_file(path), path.string());
    return parse_mpcdi(
        [&](const std::string& name) {
            const auto it = files.find(name);
            if (it == files.end()) throw_file_error(path.string() + ":" + name, "no such file in the archive");
            return it->second;
        },
        path.string());
}

Mpcdi mpcdi_from_calibration(const Setup& s, const std::vector<Mat3>& to_canvas, const std::vector<Image>& alpha,
                             const std::vector<double>& gamma) {
    CD_ASSERT(to_canvas.size() == s.projectors.size() && alpha.size() == s.projectors.size() && gamma.size() == s.projectors.size());
    Mpcdi m;
    const double cw = s.screen.width, ch = s.screen.height;
    m.buffer_width = s.screen.width, m.buffer_height = s.screen.height;
    for (std::size_t i = 0; i < s.projectors.size(); ++i) {
        const ProjectorSpec& p = s.projectors[i];
        MpcdiRegion r;
        r.id = fmt::format("projector{}", i);
        r.width = p.width, r.height = p.height;
        // The region: the projector's footprint's bounding box on the canvas, clipped to it.
        double x0 = 1, y0 = 1, x1 = 0, y1 = 0;
        for (const Point2& c : frame_corners(p.width, p.height)) {
            const Point2 q = apply(to_canvas[i], c.x, c.y);
            x0 = std::min(x0, q.x / cw), x1 = std::max(x1, q.x / cw), y0 = std::min(y0, q.y / ch), y1 = std::max(y1, q.y / ch);
        }
        r.x = std::clamp(x0, 0.0, 1.0), r.y = std::clamp(y0, 0.0, 1.0);
        r.xsize = std::max(1e-3, std::clamp(x1, 0.0, 1.0) - r.x), r.ysize = std::max(1e-3, std::clamp(y1, 0.0, 1.0) - r.y);
        r.xsize = std::min(r.xsize, 1 - r.x), r.ysize = std::min(r.ysize, 1 - r.y);
        r.grid_width = grid_nodes(p.width), r.grid_height = grid_nodes(p.height);
        r.warp.resize(std::size_t(r.grid_width) * std::size_t(r.grid_height) * 2);
        for (int j = 0; j < r.grid_height; ++j)
            for (int k = 0; k < r.grid_width; ++k) {
                const Point2 q = apply(to_canvas[i], double(k) * p.width / (r.grid_width - 1), double(j) * p.height / (r.grid_height - 1));
                const std::size_t n = std::size_t(j) * std::size_t(r.grid_width) + std::size_t(k);
                r.warp[2 * n] = float((q.x / cw - r.x) / r.xsize);
                r.warp[2 * n + 1] = float((q.y / ch - r.y) / r.ysize);
            }
        CD_ASSERT(alpha[i].width() == p.width && alpha[i].height() == p.height);
        r.alpha_gamma = gamma[i];
        r.alpha = CodeImage(p.width, p.height, 1, 8);
        const int stride = alpha[i].channels();
        for (std::size_t q = 0; q < r.alpha.value_count(); ++q) {
            const double a = std::clamp(double(alpha[i].data()[q * std::size_t(stride)]), 0.0, 1.0);
            r.alpha.data()[q] = std::uint16_t(std::lround(255 * std::pow(a, 1 / gamma[i])));
        }
        m.regions.push_back(std::move(r));
    }
    return m;
}

ImportedCalibration import_calibration(const Mpcdi& m, const Setup& s, const std::string& source, double max_fit_px) {
    const std::string file = source + "/mpcdi.xml";
    if (m.regions.size() != s.projectors.size())
        throw_user_error(file, "/MPCDI/display/buffer/region",
                         fmt::format("{} regions (one per projector of {})", s.projectors.size(), s.source),
                         fmt::format("{}", m.regions.size()), "region count differs from the projectors");
    // Normalized buffer coordinates are scaled to the canvas; its shape must agree.
    const double aspect_file = double(m.buffer_width) / m.buffer_height, aspect = double(s.screen.width) / s.screen.height;
    if (std::abs(aspect_file / aspect - 1) > 0.01)
        throw_user_error(file, "/MPCDI/display/buffer@xResolution",
                         fmt::format("a buffer of the canvas's aspect ratio {:.4g} (/screen: {}x{}) within 1 %", aspect,
                                     s.screen.width, s.screen.height),
                         fmt::format("{}x{} ({:.4g})", m.buffer_width, m.buffer_height, aspect_file), "buffer shape differs from the canvas");
    ImportedCalibration c;
    c.source = source;
    for (std::size_t i = 0; i < m.regions.size(); ++i) {
        const MpcdiRegion& r = m.regions[i];
        const ProjectorSpec& p = s.projectors[i];
        const std::string where = fmt::format("/MPCDI/display/buffer/region{}", i > 0 ? fmt::format("[{}]", i + 1) : "");
        if (r.width != p.width || r.height != p.height)
            throw_user_error(file, where + "@xResolution",
                             fmt::format("{}x{} (projector {} of {})", p.width, p.height, i, s.source),
                             fmt::format("{}x{}", r.width, r.height), "region resolution differs from the projector");
        // Grid node -> canvas pixel; the homography by least squares over every node.
        std::vector<Correspondence> pts;
        for (int j = 0; j < r.grid_height; ++j)
            for (int k = 0; k < r.grid_width; ++k) {
                const std::size_t n = std::size_t(j) * std::size_t(r.grid_width) + std::size_t(k);
                pts.push_back({{double(k) * p.width / (r.grid_width - 1), double(j) * p.height / (r.grid_height - 1)},
                               {(r.x + r.warp[2 * n] * r.xsize) * s.screen.width, (r.y + r.warp[2 * n + 1] * r.ysize) * s.screen.height}});
            }
        const Mat3 h = fit_homography_dlt(pts);
        double se = 0;
        bool finite = !h.isZero() && h.allFinite() && std::abs(h(2, 2)) > 1e-12 * h.cwiseAbs().maxCoeff();
        // No point of the frame at infinity: w keeps its sign over the corners.
        for (const Point2& q : frame_corners(p.width, p.height))
            finite = finite && (h(2, 0) * q.x + h(2, 1) * q.y + h(2, 2)) * h(2, 2) > 0;
        for (const auto& q : pts) {
            if (!finite) break;
            const Point2 a = apply(h, q.camera.x, q.camera.y);
            const double e = (a.x - q.projector.x) * (a.x - q.projector.x) + (a.y - q.projector.y) * (a.y - q.projector.y);
            finite = std::isfinite(e);
            se += e;
        }
        const double rms = finite ? std::sqrt(se / double(pts.size())) : INFINITY;
        if (!(rms <= max_fit_px))
            throw_user_error(source + "/" + warp_name(r), where,
                             fmt::format("a warp that a homography fits within {} canvas pixels RMS (a planar screen)", max_fit_px),
                             finite ? fmt::format("{:.3g} px RMS", rms) : "a degenerate warp", "warp is not a homography");
        c.to_canvas.push_back(h / h(2, 2));
        c.fit_rms_px.push_back(rms);
        Image a(p.width, p.height, 3, 1.0f);
        if (!(r.alpha.value_count() == 0))
            for (std::size_t q = 0; q < r.alpha.value_count(); ++q) {
                const float v = float(std::pow(r.alpha.data()[q] / 255.0, r.alpha_gamma));
                for (int k = 0; k < 3; ++k) a.data()[3 * q + std::size_t(k)] = v;
            }
        c.alpha.push_back(std::move(a));
        c.gamma.push_back((r.alpha.value_count() == 0) ? 2.2 : r.alpha_gamma);
    }
    return c;
}

}  // namespace compdisp::projector
