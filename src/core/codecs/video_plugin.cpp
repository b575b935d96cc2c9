// The FFmpeg video module (video_plugin.h): libavformat demuxes and muxes,
// libavcodec decodes and encodes, libswscale converts YUV to and from RGB.
// Built as a MODULE and loaded on first use, like the OpenImageIO module.
//
// Reading: RGB and grey streams (FFV1's gbrp* / gray*, the form compdisp
// writes) are unpacked value for value with
// av_read_image_line2, so drive-signal codes come back exact; YUV streams
// are converted to RGB by libswscale with the stream's own matrix and range
// (BT.709 when untagged) and bicubic chroma, as the ffmpeg command does, to
// 16-bit RGB when the stream has more than 8 bits.
// Writing: FFV1 (lossless, intra-only) in gbrp / gbrpN / gray / grayN at the
// smallest depth that holds the codes, with their bit count in a
// COMPDISP_BITS tag; H.264 (libx264) previews as 8-bit 4:2:0, BT.709 matrix,
// limited range, with the transfer and primaries tagged.
#include "core/codecs/video_plugin.h"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/imgutils.h>
#include <libavutil/opt.h>
#include <libavutil/pixdesc.h>
#include <libswscale/swscale.h>
}

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

namespace {

void set_error(char* error, std::size_t size, const std::string& text) {
    if (error && size) std::snprintf(error, size, "%s", text.c_str());
}

std::string av_error(int code) {
    char buf[AV_ERROR_MAX_STRING_SIZE] = "";
    av_strerror(code, buf, sizeof buf);
    return buf;
}

void copy_name(char* dst, std::size_t size, const char* src) { std::snprintf(dst, size, "%s", src ? src : ""); }

const char* transfer_name(AVColorTransferCharacteristic t) {
    switch (t) {
    case AVCOL_TRC_SMPTE2084: return "pq";
    case AVCOL_TRC_ARIB_STD_B67: return "hlg";
    case AVCOL_TRC_IEC61966_2_1: return "srgb";
    case AVCOL_TRC_BT709: case AVCOL_TRC_BT2020_10: case AVCOL_TRC_BT2020_12: case AVCOL_TRC_SMPTE170M: return "bt709";
    case AVCOL_TRC_LINEAR: return "linear";
    default: return "";
    }
}

const char* primaries_name(AVColorPrimaries p) {
    switch (p) {
    case AVCOL_PRI_BT709: return "bt709";
    case AVCOL_PRI_BT2020: return "bt2020";
    default: return "";
    }
}

// ---------------------------------------------------------------- reading

struct Reader {
    std::string path;
    AVFormatContext* format = nullptr;
    AVCodecContext* codec = nullptr;
    AVPacket* packet = nullptr;
    AVFrame* frame = nullptr;
    SwsContext* sws = nullptr;
    int stream = -1;
    int next = 0;  // the index of the frame the decoder gives next
    bool drained = false;
    CompdispVideoInfo info{};
    bool yuv = false;

    ~Reader() {
        sws_freeContext(sws);
        av_frame_free(&frame);
        av_packet_free(&packet);
        avcodec_free_context(&codec);
        avformat_close_input(&format);
    }
};

// Counts the stream's packets (one per frame for the codecs compdisp reads)
// when the container does not record the frame count (Matroska).
int count_frames(const char* path, int stream, std::string& error) {
    AVFormatContext* f = nullptr;
    if (int e = avformat_open_input(&f, path, nullptr, nullptr); e < 0) {
        error = av_error(e);
        return -1;
    }
    AVPacket* p = av_packet_alloc();
    int n = 0;
    while (av_read_frame(f, p) >= 0) {
        if (p->stream_index == stream) ++n;
        av_packet_unref(p);
    }
    av_packet_free(&p);
    avformat_close_input(&f);
    return n;
}

bool open_decoder(Reader& r, std::string& error) {
    if (int e = avformat_open_input(&r.format, r.path.c_str(), nullptr, nullptr); e < 0) {
        error = "cannot open video: " + av_error(e);
        return false;
    }
    if (int e = avformat_find_stream_info(r.format, nullptr); e < 0) {
        error = "cannot read the stream information: " + av_error(e);
        return false;
    }
    const AVCodec* dec = nullptr;
    r.stream = av_find_best_stream(r.format, AVMEDIA_TYPE_VIDEO, -1, -1, &dec, 0);
    if (r.stream < 0 || !dec) {
        error = r.stream == AVERROR_DECODER_NOT_FOUND ? "no decoder for its video stream" : "no video stream";
        return false;
    }
    AVStream* st = r.format->streams[r.stream];
    r.codec = avcodec_alloc_context3(dec);
    avcodec_parameters_to_context(r.codec, st->codecpar);
    r.codec->thread_count = 0;  // FFmpeg's own choice (frame and slice threads)
    if (int e = avcodec_open2(r.codec, dec, nullptr); e < 0) {
        error = "cannot open the " + std::string(dec->name) + " decoder: " + av_error(e);
        return false;
    }
    r.packet = av_packet_alloc();
    r.frame = av_frame_alloc();
    r.next = 0;
    r.drained = false;
    return true;
}

// The next decoded frame into r.frame; false at the end of the stream.
bool decode_next(Reader& r, std::string& error) {
    for (;;) {
        const int got = avcodec_receive_frame(r.codec, r.frame);
        if (got == 0) return true;
        if (got == AVERROR_EOF) return false;
        if (got != AVERROR(EAGAIN)) {
            error = "cannot decode frame: " + av_error(got);
            return false;
        }
        if (r.drained) return false;
        const int e = av_read_frame(r.format, r.packet);
        if (e < 0) {
            avcodec_send_packet(r.codec, nullptr);  // flush: the frames still in the decoder
            r.drained = true;
            continue;
        }
        if (r.packet->stream_index == r.stream) {
            const int s = avcodec_send_packet(r.codec, r.packet);
            if (s < 0 && s != AVERROR(EAGAIN)) {
                av_packet_unref(r.packet);
                error = "cannot decode packet: " + av_error(s);
                return false;
            }
        }
        av_packet_unref(r.packet);
    }
}

int sws_colorspace(AVColorSpace c) {
    switch (c) {
    case AVCOL_SPC_BT2020_NCL: case AVCOL_SPC_BT2020_CL: return SWS_CS_BT2020;
    case AVCOL_SPC_SMPTE170M: case AVCOL_SPC_BT470BG: return SWS_CS_ITU601;
    default: return SWS_CS_ITU709;
    }
}

// r.frame -> interleaved values of info.sample_bits.
bool convert_frame(Reader& r, std::uint16_t* out, std::string& error) {
    const AVFrame* f = r.frame;
    const int w = r.info.width, h = r.info.height, ch = r.info.channels;
    if (f->width != w || f->height != h) {
        error = "frame size changes within the stream";
        return false;
    }
    const auto fmt = static_cast<AVPixelFormat>(f->format);
    if (!r.yuv) {
        // RGB or grey: each component's values as they are (exact codes).
        const AVPixFmtDescriptor* d = av_pix_fmt_desc_get(fmt);
        const int comp[3] = {0, 1, 2};  // R, G, B (or Y) in the descriptor's order
        std::vector<std::uint16_t> line(static_cast<std::size_t>(w));
        for (int y = 0; y < h; ++y)
            for (int c = 0; c < ch; ++c) {
                av_read_image_line2(line.data(), const_cast<const uint8_t**>(f->data), f->linesize, d, 0, y, comp[c], w,
                                    0, 2);
                std::uint16_t* row = out + std::size_t(y) * w * ch;
                for (int x = 0; x < w; ++x) row[std::size_t(x) * ch + c] = line[std::size_t(x)];
            }
        return true;
    }
    const AVPixelFormat dst = r.info.sample_bits > 8 ? AV_PIX_FMT_RGB48 : AV_PIX_FMT_RGB24;
    r.sws = sws_getCachedContext(r.sws, w, h, fmt, w, h, dst, SWS_BICUBIC | SWS_ACCURATE_RND,
                                 nullptr, nullptr, nullptr);
    if (!r.sws) {
        error = std::string("cannot convert ") + av_get_pix_fmt_name(fmt) + " to RGB";
        return false;
    }
    const int* coeffs = sws_getCoefficients(sws_colorspace(f->colorspace));
    const int src_full = f->color_range == AVCOL_RANGE_JPEG ? 1 : 0;
    sws_setColorspaceDetails(r.sws, coeffs, src_full, coeffs, 1, 0, 1 << 16, 1 << 16);
    const int bytes = dst == AV_PIX_FMT_RGB48 ? 2 : 1;
    std::vector<std::uint8_t> rgb(std::size_t(w) * h * 3 * bytes);
    uint8_t* planes[4] = {rgb.data(), nullptr, nullptr, nullptr};
    int strides[4] = {w * 3 * bytes, 0, 0, 0};
    sws_scale(r.sws, f->data, f->linesize, 0, h, planes, strides);
    const std::size_t n = std::size_t(w) * h * 3;
    if (bytes == 2) std::memcpy(out, rgb.data(), n * 2);  // RGB48 is native-endian (little on x86-64)
    else for (std::size_t i = 0; i < n; ++i) out[i] = rgb[i];
    return true;
}

void* video_open(const char* path, CompdispVideoInfo* info, char* error, std::size_t error_size) {
    auto r = std::make_unique<Reader>();
    r->path = path;
    std::string why;
    if (!open_decoder(*r, why)) {
        set_error(error, error_size, why);
        return nullptr;
    }
    const AVStream* st = r->format->streams[r->stream];
    const AVCodecParameters* par = st->codecpar;
    const auto fmt = static_cast<AVPixelFormat>(par->format);
    const AVPixFmtDescriptor* d = av_pix_fmt_desc_get(fmt);
    if (!d || par->width <= 0 || par->height <= 0) {
        set_error(error, error_size, "video stream without a known pixel format or size");
        return nullptr;
    }
    CompdispVideoInfo& i = r->info;
    i.width = par->width;
    i.height = par->height;
    i.stream_bits = d->comp[0].depth;
    const bool rgb = (d->flags & AV_PIX_FMT_FLAG_RGB) != 0;
    const bool grey = d->nb_components <= 2 && !rgb;
    r->yuv = !rgb && !grey;
    if ((d->flags & (AV_PIX_FMT_FLAG_PAL | AV_PIX_FMT_FLAG_BITSTREAM | AV_PIX_FMT_FLAG_FLOAT)) ||
        i.stream_bits > 16) {
        set_error(error, error_size, std::string("unsupported pixel format ") + d->name);
        return nullptr;
    }
    i.channels = grey ? 1 : 3;
    i.sample_bits = r->yuv ? (i.stream_bits > 8 ? 16 : 8) : i.stream_bits;
    i.significant_bits = i.stream_bits;
    if (const AVDictionaryEntry* t = av_dict_get(st->metadata, "COMPDISP_BITS", nullptr, 0)) {
        const int b = std::atoi(t->value);
        if (b >= 1 && b <= i.stream_bits && !r->yuv) i.significant_bits = b;
    }
    AVRational rate = av_guess_frame_rate(r->format, const_cast<AVStream*>(st), nullptr);
    if (rate.num <= 0 || rate.den <= 0) rate = {0, 1};
    i.rate_num = rate.num;
    i.rate_den = rate.den;
    i.frames = int(st->nb_frames);
    if (i.frames <= 0) {
        std::string count_error;
        i.frames = count_frames(path, r->stream, count_error);
        if (i.frames < 0) {
            set_error(error, error_size, "cannot count frames: " + count_error);
            return nullptr;
        }
    }
    copy_name(i.codec, sizeof i.codec, avcodec_get_name(par->codec_id));
    copy_name(i.pix_fmt, sizeof i.pix_fmt, d->name);
    copy_name(i.transfer, sizeof i.transfer, transfer_name(par->color_trc));
    copy_name(i.primaries, sizeof i.primaries, primaries_name(par->color_primaries));
    *info = i;
    return r.release();
}

int video_read_frame(void* handle, int index, std::uint16_t* out, char* error, std::size_t error_size) {
    auto& r = *static_cast<Reader*>(handle);
    std::string why;
    if (index < 0 || index >= r.info.frames) {
        set_error(error, error_size, "frame " + std::to_string(index) + " outside 0.." + std::to_string(r.info.frames - 1));
        return 0;
    }
    if (index < r.next) {  // rewind: reopen and decode from the start
        sws_freeContext(r.sws);
        r.sws = nullptr;
        av_frame_free(&r.frame);
        av_packet_free(&r.packet);
        avcodec_free_context(&r.codec);
        avformat_close_input(&r.format);
        if (!open_decoder(r, why)) {
            set_error(error, error_size, why);
            return 0;
        }
    }
    while (r.next <= index) {
        if (!decode_next(r, why)) {
            set_error(error, error_size,
                      why.empty() ? "the stream ends after " + std::to_string(r.next) + " frames" : why);
            return 0;
        }
        ++r.next;
    }
    if (!convert_frame(r, out, why)) {
        set_error(error, error_size, why);
        return 0;
    }
    return 1;
}

void video_close(void* handle) { delete static_cast<Reader*>(handle); }

// ---------------------------------------------------------------- writing

struct Writer {
    AVFormatContext* format = nullptr;
    AVCodecContext* codec = nullptr;
    AVStream* stream = nullptr;
    AVFrame* frame = nullptr;
    AVPacket* packet = nullptr;
    SwsContext* sws = nullptr;
    CompdispVideoOutput out{};
    bool ffv1 = false;
    bool header_written = false;
    std::int64_t pts = 0;

    ~Writer() {
        sws_freeContext(sws);
        av_frame_free(&frame);
        av_packet_free(&packet);
        avcodec_free_context(&codec);
        if (format) {
            if (format->pb && !(format->oformat->flags & AVFMT_NOFILE)) avio_closep(&format->pb);
            avformat_free_context(format);
        }
    }
};

AVPixelFormat ffv1_format(int channels, int bits, int& depth) {
    static const int depths[] = {8, 9, 10, 12, 14, 16};
    depth = 16;
    for (int d : depths)
        if (bits <= d) {
            depth = d;
            break;
        }
    if (channels == 1) {
        if (depth == 14) depth = 16;  // no gray14 in FFV1
        switch (depth) {
        case 8: return AV_PIX_FMT_GRAY8;
        case 9: return AV_PIX_FMT_GRAY9;
        case 10: return AV_PIX_FMT_GRAY10;
        case 12: return AV_PIX_FMT_GRAY12;
        default: return AV_PIX_FMT_GRAY16;
        }
    }
    switch (depth) {
    case 8: return AV_PIX_FMT_GBRP;
    case 9: return AV_PIX_FMT_GBRP9;
    case 10: return AV_PIX_FMT_GBRP10;
    case 12: return AV_PIX_FMT_GBRP12;
    case 14: return AV_PIX_FMT_GBRP14;
    default: return AV_PIX_FMT_GBRP16;
    }
}

AVColorTransferCharacteristic transfer_tag(const std::string& t) {
    if (t == "pq") return AVCOL_TRC_SMPTE2084;
    if (t == "hlg") return AVCOL_TRC_ARIB_STD_B67;
    if (t == "srgb") return AVCOL_TRC_IEC61966_2_1;
    if (t == "bt709") return AVCOL_TRC_BT709;
    if (t == "linear") return AVCOL_TRC_LINEAR;
    return AVCOL_TRC_UNSPECIFIED;
}

bool drain(Writer& w, std::string& error) {
    for (;;) {
        const int e = avcodec_receive_packet(w.codec, w.packet);
        if (e == AVERROR(EAGAIN) || e == AVERROR_EOF) return true;
        if (e < 0) {
            error = "cannot encode: " + av_error(e);
            return false;
        }
        av_packet_rescale_ts(w.packet, w.codec->time_base, w.stream->time_base);
        w.packet->stream_index = w.stream->index;
        const int m = av_interleaved_write_frame(w.format, w.packet);
        if (m < 0) {
            error = "cannot write: " + av_error(m);
            return false;
        }
    }
}

void* video_create(const char* path, const CompdispVideoOutput* o, char* error, std::size_t error_size) {
    auto w = std::make_unique<Writer>();
    w->out = *o;
    const std::string codec_name = o->codec ? o->codec : "";
    w->ffv1 = codec_name == "ffv1";
    if (!w->ffv1 && codec_name != "h264") {
        set_error(error, error_size, "codec " + codec_name + " (allowed: ffv1, h264)");
        return nullptr;
    }
    if (avformat_alloc_output_context2(&w->format, nullptr, nullptr, path) < 0 || !w->format) {
        set_error(error, error_size, "no container for this file name (use .mkv for FFV1, .mkv or .mp4 for H.264)");
        return nullptr;
    }
    const AVCodec* enc = w->ffv1 ? avcodec_find_encoder(AV_CODEC_ID_FFV1) : avcodec_find_encoder_by_name("libx264");
    if (!enc) {
        set_error(error, error_size, w->ffv1 ? "FFmpeg has no FFV1 encoder" : "FFmpeg has no libx264 encoder");
        return nullptr;
    }
    w->codec = avcodec_alloc_context3(enc);
    AVCodecContext* c = w->codec;
    c->width = o->width;
    c->height = o->height;
    c->time_base = AVRational{o->rate_den, o->rate_num};
    c->framerate = AVRational{o->rate_num, o->rate_den};
    int depth = 8;
    if (w->ffv1) {
        c->pix_fmt = ffv1_format(o->channels, o->bits, depth);
        c->gop_size = 1;  // every frame a key frame: any frame decodes on its own
        c->bits_per_raw_sample = depth;
        c->level = 3;
        av_opt_set_int(c->priv_data, "slicecrc", 1, 0);
        c->color_range = AVCOL_RANGE_JPEG;
        c->colorspace = o->channels == 1 ? AVCOL_SPC_UNSPECIFIED : AVCOL_SPC_RGB;
        c->thread_count = 1;
    } else {
        if (o->width % 2 || o->height % 2) {
            set_error(error, error_size,
                      "an H.264 preview (4:2:0) needs an even width and height; found " + std::to_string(o->width) + "x" +
                          std::to_string(o->height));
            return nullptr;
        }
        c->pix_fmt = AV_PIX_FMT_YUV420P;
        c->color_range = AVCOL_RANGE_MPEG;
        c->colorspace = AVCOL_SPC_BT709;
        av_opt_set(c->priv_data, "preset", "medium", 0);
        av_opt_set(c->priv_data, "crf", "18", 0);
        c->thread_count = 0;
    }
    const std::string primaries = o->primaries ? o->primaries : "bt709";
    c->color_primaries = primaries == "bt2020" ? AVCOL_PRI_BT2020 : AVCOL_PRI_BT709;
    c->color_trc = transfer_tag(o->transfer ? o->transfer : "");
    if (w->format->oformat->flags & AVFMT_GLOBALHEADER) c->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
    if (int e = avcodec_open2(c, enc, nullptr); e < 0) {
        set_error(error, error_size, std::string("cannot open the ") + enc->name + " encoder: " + av_error(e));
        return nullptr;
    }
    w->stream = avformat_new_stream(w->format, nullptr);
    w->stream->time_base = c->time_base;
    w->stream->avg_frame_rate = c->framerate;  // a short clip's rate is not left to the muxer's estimate
    w->stream->r_frame_rate = c->framerate;
    avcodec_parameters_from_context(w->stream->codecpar, c);
    if (w->ffv1) av_dict_set(&w->stream->metadata, "COMPDISP_BITS", std::to_string(o->bits).c_str(), 0);
    if (!(w->format->oformat->flags & AVFMT_NOFILE))
        if (int e = avio_open(&w->format->pb, path, AVIO_FLAG_WRITE); e < 0) {
            set_error(error, error_size, "cannot create file: " + av_error(e));
            return nullptr;
        }
    if (int e = avformat_write_header(w->format, nullptr); e < 0) {
        set_error(error, error_size, "cannot write the header: " + av_error(e));
        return nullptr;
    }
    w->header_written = true;
    w->frame = av_frame_alloc();
    w->frame->format = c->pix_fmt;
    w->frame->width = c->width;
    w->frame->height = c->height;
    w->frame->color_range = c->color_range;
    w->frame->colorspace = c->colorspace;
    w->frame->color_primaries = c->color_primaries;
    w->frame->color_trc = c->color_trc;
    if (av_frame_get_buffer(w->frame, 0) < 0) {
        set_error(error, error_size, "out of memory for a frame");
        return nullptr;
    }
    w->packet = av_packet_alloc();
    return w.release();
}

int video_write_frame(void* handle, const std::uint16_t* codes, char* error, std::size_t error_size) {
    auto& w = *static_cast<Writer*>(handle);
    const int width = w.out.width, height = w.out.height, ch = w.out.channels;
    // A fresh buffer per frame: the encoder may still hold a reference to the last one.
    av_frame_unref(w.frame);
    w.frame->format = w.codec->pix_fmt;
    w.frame->width = w.codec->width;
    w.frame->height = w.codec->height;
    w.frame->color_range = w.codec->color_range;
    w.frame->colorspace = w.codec->colorspace;
    w.frame->color_primaries = w.codec->color_primaries;
    w.frame->color_trc = w.codec->color_trc;
    if (av_frame_get_buffer(w.frame, 0) < 0) {
        set_error(error, error_size, "out of memory for a frame");
        return 0;
    }
    AVFrame* f = w.frame;
    if (w.ffv1) {
        // Codes as they are, one plane per component (gbrp: G, B, R).
        // av_write_image_line2 ORs values into the planes, so they start at zero.
        const AVPixFmtDescriptor* d = av_pix_fmt_desc_get(static_cast<AVPixelFormat>(f->format));
        for (int p = 0; p < 4 && f->data[p]; ++p) std::memset(f->data[p], 0, std::size_t(f->linesize[p]) * std::size_t(height));
        std::vector<std::uint16_t> line(static_cast<std::size_t>(width));
        for (int y = 0; y < height; ++y)
            for (int c = 0; c < ch; ++c) {
                const std::uint16_t* row = codes + std::size_t(y) * width * ch;
                for (int x = 0; x < width; ++x) line[std::size_t(x)] = row[std::size_t(x) * ch + c];
                av_write_image_line2(line.data(), f->data, f->linesize, d, 0, y, c, width, 2);
            }
    } else {
        // An 8-bit RGB preview of the codes (grey repeated), then BT.709 limited-range YUV.
        const int shift = w.out.bits > 8 ? w.out.bits - 8 : 0;
        const double up = w.out.bits < 8 ? 255.0 / double((1 << w.out.bits) - 1) : 1.0;
        std::vector<std::uint8_t> rgb(std::size_t(width) * height * 3);
        for (std::size_t i = 0; i < std::size_t(width) * height; ++i)
            for (int c = 0; c < 3; ++c) {
                const std::uint16_t v = codes[i * ch + (ch == 1 ? 0 : c)];
                rgb[i * 3 + c] = std::uint8_t(std::min(255.0, double(v >> shift) * up + (up > 1 ? 0.5 : 0)));
            }
        w.sws = sws_getCachedContext(w.sws, width, height, AV_PIX_FMT_RGB24, width, height, AV_PIX_FMT_YUV420P,
                                     SWS_BICUBIC | SWS_ACCURATE_RND, nullptr, nullptr, nullptr);
        const int* coeffs = sws_getCoefficients(SWS_CS_ITU709);
        sws_setColorspaceDetails(w.sws, coeffs, 1, coeffs, 0, 0, 1 << 16, 1 << 16);
        const uint8_t* src[4] = {rgb.data(), nullptr, nullptr, nullptr};
        const int stride[4] = {width * 3, 0, 0, 0};
        sws_scale(w.sws, src, stride, 0, height, f->data, f->linesize);
    }
    f->pts = w.pts++;
    std::string why;
    const int e = avcodec_send_frame(w.codec, f);
    if (e < 0) {
        set_error(error, error_size, "cannot encode: " + av_error(e));
        return 0;
    }
    if (!drain(w, why)) {
        set_error(error, error_size, why);
        return 0;
    }
    return 1;
}

int video_finish(void* handle, char* error, std::size_t error_size) {
    std::unique_ptr<Writer> w(static_cast<Writer*>(handle));
    std::string why;
    avcodec_send_frame(w->codec, nullptr);
    if (!drain(*w, why)) {
        set_error(error, error_size, why);
        return 0;
    }
    if (int e = av_write_trailer(w->format); e < 0) {
        set_error(error, error_size, "cannot write the trailer: " + av_error(e));
        return 0;
    }
    return 1;
}

const CompdispVideoApi kApi = {kCompdispVideoAbi, video_open, video_read_frame, video_close,
                               video_create, video_write_frame, video_finish};

}  // namespace

extern "C" __attribute__((visibility("default"))) const CompdispVideoApi* compdisp_video_api(void) {
    // compdisp reports every failure itself in one line; FFmpeg's own log
    // (encoder statistics, decoder warnings) would interleave with it.
    av_log_set_level(AV_LOG_QUIET);
    return &kApi;
}
