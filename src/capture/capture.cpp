// The capture folder (Open3D RealSense recorder layout):
//   camera_intrinsic.json  {"width", "height", "intrinsic_matrix": [fx,0,0, 0,fy,0, cx,cy,1] (column-major),
//                           optional "depth_scale" (metres per depth unit, default 0.001),
//                           optional "depth_focal_px" (the depth imagers' focal length in the mode
//                           recorded, px: 1004.7 at the D415's 1280x720, 665.6 at 848x480; absent = not known)}
//   color/NNNNNN.{jpg,png}  8-bit RGB
//   depth/NNNNNN.png        16-bit grayscale, aligned to colour, 0 = no data
// Every failure is an InputError of one line naming the file and what is wrong.
#include "facereg/capture/capture.hpp"

#include <dlib/image_io.h>
#include <jpeglib.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>

#include "facereg/core/error.hpp"
#include "facereg/core/output_file.hpp"

namespace facereg {
namespace {

namespace fs = std::filesystem;

[[noreturn]] void fail(const fs::path& file, const std::string& what) { throw InputError(file.string() + ": " + what); }

std::string frame_name(int frame) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%06d", frame);
  return buf;
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

// Regular files in `dir` with one of `exts` (lower-case, with dot), sorted by name; not the
// temporaries of an interrupted write (output_file.hpp).
std::vector<fs::path> list_files(const fs::path& dir, const std::vector<std::string>& exts) {
  std::vector<fs::path> out;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) fail(dir, "missing folder");
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (!entry.is_regular_file() || is_temporary_name(entry.path().string())) continue;
    const std::string ext = lower(entry.path().extension().string());
    if (std::find(exts.begin(), exts.end(), ext) != exts.end()) out.push_back(entry.path());
  }
  if (ec) fail(dir, "cannot list: " + ec.message());
  std::sort(out.begin(), out.end());
  return out;
}

// Reads and validates camera_intrinsic.json into `cap.camera` and `cap.depth_scale`.
void read_intrinsics(const fs::path& file, Capture& cap) {
  std::ifstream in(file);
  if (!in) fail(file, fs::exists(file) ? "cannot open" : "missing");
  nlohmann::json j;
  try {
    in >> j;
  } catch (const nlohmann::json::exception& e) {
    const std::string what = e.what();  // "[json.exception.parse_error.101] parse error at line 1, ..."
    fail(file, "not valid JSON (" + what.substr(what.find("] ") == std::string::npos ? 0 : what.find("] ") + 2) + ")");
  }
  if (!j.is_object()) fail(file, "not a JSON object");
  auto positive_int = [&](const char* key) {
    if (!j.contains(key)) fail(file, std::string("missing key \"") + key + "\"");
    if (!j[key].is_number_integer() || j[key].get<long long>() <= 0 || j[key].get<long long>() > 100000)
      fail(file, std::string("\"") + key + "\" must be a positive integer");
    return j[key].get<int>();
  };
  cap.camera.width = positive_int("width");
  cap.camera.height = positive_int("height");
  if (!j.contains("intrinsic_matrix")) fail(file, "missing key \"intrinsic_matrix\"");
  const auto& k = j["intrinsic_matrix"];
  if (!k.is_array() || k.size() != 9 || !std::all_of(k.begin(), k.end(), [](const nlohmann::json& v) { return v.is_number(); }))
    fail(file, "\"intrinsic_matrix\" must be 9 numbers (column-major 3x3)");
  double m[9];
  for (int i = 0; i < 9; ++i) m[i] = k[i].get<double>();
  // Column-major: m[0] = fx, m[4] = fy, m[6] = cx, m[7] = cy, m[8] = 1.
  if (!(m[0] > 0) || !(m[4] > 0) || !std::isfinite(m[0]) || !std::isfinite(m[4]) || !std::isfinite(m[6]) || !std::isfinite(m[7]))
    fail(file, "\"intrinsic_matrix\" needs finite fx, fy > 0 and finite cx, cy");
  if (std::abs(m[8] - 1.0) > 1e-9 || m[2] != 0 || m[5] != 0)
    fail(file, "\"intrinsic_matrix\" is not a pinhole matrix in column-major order [fx,0,0, 0,fy,0, cx,cy,1]");
  cap.camera.fx = m[0];
  cap.camera.fy = m[4];
  cap.camera.cx = m[6];
  cap.camera.cy = m[7];
  cap.depth_scale = 0.001;
  if (j.contains("depth_scale")) {
    if (!j["depth_scale"].is_number() || !(j["depth_scale"].get<double>() > 0) || !std::isfinite(j["depth_scale"].get<double>()))
      fail(file, "\"depth_scale\" must be a positive number (metres per depth unit)");
    cap.depth_scale = j["depth_scale"].get<double>();
  }
  cap.depth_focal_px = 0;
  if (j.contains("depth_focal_px")) {
    const nlohmann::json& f = j["depth_focal_px"];
    if (!f.is_number() || !(f.get<double>() >= 50 && f.get<double>() <= 20000))
      fail(file, "\"depth_focal_px\" must be a number 50..20000 (the depth imagers' focal length in the recorded mode, px)");
    cap.depth_focal_px = f.get<double>();
  }
}

void check_size(const fs::path& file, long width, long height, const PinholeCamera& cam) {
  if (width != cam.width || height != cam.height)
    fail(file, "image is " + std::to_string(width) + "x" + std::to_string(height) + " but camera_intrinsic.json says " +
                   std::to_string(cam.width) + "x" + std::to_string(cam.height));
}

std::string read_bytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

enum class ImageKind { png, jpeg };

// The kind and pixel size a PNG (IHDR) or JPEG (SOF marker) header declares, read before any
// decoding: libpng and libjpeg allocate the whole picture from it, so a 70-byte PNG declaring
// 1000000 x 1000000 pixels would ask for terabytes. Anything else (BMP, GIF: formats dlib would
// also decode, as large as their headers say) is refused; so is a JPEG without a frame header.
ImageKind check_header(const fs::path& file, const std::string& bytes, const PinholeCamera& cam) {
  const auto at = [&bytes](size_t i) { return static_cast<unsigned char>(bytes[i]); };
  const auto be16 = [&at](size_t i) { return static_cast<long>(at(i)) << 8 | at(i + 1); };
  if (bytes.size() >= 24 && bytes.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0 && bytes.compare(12, 4, "IHDR") == 0) {
    check_size(file, be16(16) << 16 | be16(18), be16(20) << 16 | be16(22), cam);
    return ImageKind::png;
  }
  if (bytes.compare(0, 4, "\x89PNG") == 0) fail(file, "corrupt PNG (no image header)");
  if (bytes.size() < 4 || at(0) != 0xff || at(1) != 0xd8) fail(file, "corrupt or not an image (neither a PNG nor a JPEG)");
  // JPEG segments: FF, marker, 16-bit length (including itself); the frame header SOFn holds
  // precision, height, width. Standalone markers (RSTn, TEM) carry no length.
  size_t i = 2;
  while (i + 4 <= bytes.size()) {
    if (at(i) != 0xff) break;
    const unsigned marker = at(i + 1);
    if (marker == 0xff) {  // fill byte
      ++i;
      continue;
    }
    if (marker == 0x01 || (marker >= 0xd0 && marker <= 0xd7)) {
      i += 2;
      continue;
    }
    const bool frame = marker >= 0xc0 && marker <= 0xcf && marker != 0xc4 && marker != 0xc8 && marker != 0xcc;
    if (frame && i + 9 <= bytes.size()) {
      check_size(file, be16(i + 7), be16(i + 5), cam);
      return ImageKind::jpeg;
    }
    if (marker == 0xda || marker == 0xd9) break;  // scan data or the end, and no frame header before it
    i += 2 + static_cast<size_t>(be16(i + 2));
  }
  fail(file, "corrupt JPEG (no frame header with the picture's size)");
}

Image<uint16_t> read_depth(const fs::path& file, const PinholeCamera& cam) {
  if (check_header(file, read_bytes(file), cam) != ImageKind::png) fail(file, "depth must be a 16-bit single-channel PNG (found a JPEG)");
  dlib::array2d<uint16_t> img;
  try {
    dlib::png_loader png(file.string());
    // An 8-bit or colour "depth" is a different product (a visualisation), not metric depth.
    if (!png.is_gray() || png.bit_depth() != 16)
      fail(file, "depth must be a 16-bit single-channel PNG (found " + std::to_string(png.bit_depth()) + "-bit " +
                     (png.is_gray() ? "gray" : "colour") + ")");
    png.get_image(img);
  } catch (const dlib::image_load_error& e) {
    fail(file, std::string("corrupt or unreadable PNG (") + e.what() + ")");
  }
  check_size(file, img.nc(), img.nr(), cam);
  Image<uint16_t> out(cam.width, cam.height);
  bool any = false, unsaturated = false;
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      out(x, y) = img[y][x];
      any |= img[y][x] != 0;
      unsaturated |= img[y][x] != 0 && img[y][x] != 65535;
    }
  if (!any) fail(file, "depth is zero everywhere (no data)");
  if (!unsaturated) fail(file, "depth is saturated everywhere (65535: no data)");
  return out;
}

// libjpeg fills a cut-off JPEG with grey and only warns (dlib passes it on as a picture): a
// complete JPEG ends with the end-of-image marker FF D9, which cannot occur inside the
// entropy-coded data (an FF there is always followed by 00 or a restart marker).
void check_jpeg_complete(const fs::path& file, std::string bytes) {
  while (!bytes.empty() && bytes.back() == '\0') bytes.pop_back();  // padding some writers add
  const auto at = [&bytes](size_t i) { return static_cast<unsigned char>(bytes[i]); };
  if (bytes.size() < 4 || at(bytes.size() - 2) != 0xff || at(bytes.size() - 1) != 0xd9)
    fail(file, "JPEG cut short (no end-of-image marker): copied halfway?");
}

// libjpeg reports through callbacks. dlib's JPEG loader leaves its error exit by longjmp past
// its own row vector (a leak per corrupt file, fuzz_color) and lets libjpeg print its warnings
// ("Corrupt JPEG data: ...") on stderr beside our one line. Here an error jumps back to
// decode_jpeg, and a warning (corrupt data libjpeg would fill with grey) is an error too.
struct JpegErrors {
  jpeg_error_mgr pub;
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX] = {};
};

[[noreturn]] void jpeg_fail(j_common_ptr cinfo) {
  auto* errors = reinterpret_cast<JpegErrors*>(cinfo->err);
  (*cinfo->err->format_message)(cinfo, errors->message);
  std::longjmp(errors->jump, 1);
}

void jpeg_message(j_common_ptr cinfo, int level) {
  if (level < 0) jpeg_fail(cinfo);  // a warning; levels >= 0 are traces, not printed
}

// The JPEG `bytes` of `file` as 8-bit RGB into `out` (libjpeg converts a grey one). `out` is the
// caller's: a local changed after setjmp would be indeterminate after the jump.
void decode_jpeg(const fs::path& file, const std::string& bytes, Image<Rgb>& out) {
  jpeg_decompress_struct cinfo{};
  JpegErrors errors;
  cinfo.err = jpeg_std_error(&errors.pub);
  errors.pub.error_exit = jpeg_fail;
  errors.pub.emit_message = jpeg_message;
  if (setjmp(errors.jump)) {
    jpeg_destroy_decompress(&cinfo);
    fail(file, std::string("corrupt or unreadable JPEG (") + errors.message + ")");
  }
  jpeg_create_decompress(&cinfo);
  jpeg_mem_src(&cinfo, reinterpret_cast<const unsigned char*>(bytes.data()), static_cast<unsigned long>(bytes.size()));
  jpeg_read_header(&cinfo, TRUE);
  cinfo.out_color_space = JCS_RGB;
  jpeg_start_decompress(&cinfo);
  out = Image<Rgb>(static_cast<int>(cinfo.output_width), static_cast<int>(cinfo.output_height));
  static_assert(sizeof(Rgb) == 3, "rows are written as RGB triples");
  while (cinfo.output_scanline < cinfo.output_height) {
    JSAMPROW row = reinterpret_cast<JSAMPROW>(&out(0, static_cast<int>(cinfo.output_scanline)));
    jpeg_read_scanlines(&cinfo, &row, 1);
  }
  jpeg_finish_decompress(&cinfo);
  jpeg_destroy_decompress(&cinfo);
}

Image<Rgb> read_color(const fs::path& file, const PinholeCamera& cam) {
  const std::string bytes = read_bytes(file);
  const ImageKind kind = check_header(file, bytes, cam);
  if (kind == ImageKind::jpeg) {
    check_jpeg_complete(file, bytes);
    Image<Rgb> out;
    decode_jpeg(file, bytes, out);
    check_size(file, out.width, out.height, cam);
    return out;
  }
  dlib::array2d<dlib::rgb_pixel> img;
  try {
    dlib::png_loader(file.string()).get_image(img);
  } catch (const dlib::image_load_error& e) {
    fail(file, std::string("corrupt or unreadable image (") + e.what() + ")");
  }
  check_size(file, img.nc(), img.nr(), cam);
  Image<Rgb> out(cam.width, cam.height);
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) out(x, y) = {img[y][x].red, img[y][x].green, img[y][x].blue};
  return out;
}

}  // namespace

int count_frames(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) fail(dir, fs::exists(dir, ec) ? "not a capture folder" : "missing capture folder");
  const auto files = list_files(fs::path(dir) / "depth", {".png"});
  if (files.empty()) fail(fs::path(dir) / "depth", "no depth frames (*.png)");
  return static_cast<int>(files.size());
}

std::vector<Vec3> depth_points(const Capture& cap, const Image<uint8_t>* skip) {
  std::vector<Vec3> pts;
  pts.reserve(cap.depth.data.size());
  for (int y = 0; y < cap.depth.height; ++y)
    for (int x = 0; x < cap.depth.width; ++x)
      if (cap.depth(x, y) && !(skip && (*skip)(x, y))) pts.push_back(cap.camera.unproject(x, y, cap.depth_mm(x, y)));
  return pts;
}

Capture read_capture(const std::string& dir, int frame, bool with_color) {
  const fs::path root(dir);
  if (!fs::is_directory(root)) fail(root, fs::exists(root) ? "not a capture folder" : "missing capture folder");
  Capture cap;
  read_intrinsics(root / "camera_intrinsic.json", cap);
  const auto depths = list_files(root / "depth", {".png"});
  if (depths.empty()) fail(root / "depth", "no depth frames (*.png)");
  if (frame < 0 || frame >= static_cast<int>(depths.size()))
    fail(root / "depth", "frame " + std::to_string(frame) + " requested but there are " + std::to_string(depths.size()));
  const fs::path depth_file = depths[frame];
  if (!with_color) {
    cap.depth = read_depth(depth_file, cap.camera);
    return cap;
  }
  // Colour pairs with depth by file stem (the recorder writes both with the same number); the
  // sorted index is the fallback for folders numbered differently but in step.
  const auto colors = list_files(root / "color", {".png", ".jpg", ".jpeg"});
  fs::path color_file;
  for (const auto& c : colors)
    if (c.stem() == depth_file.stem()) color_file = c;
  if (color_file.empty()) {
    if (colors.size() != depths.size())
      fail(root / "color" / (depth_file.stem().string() + ".{png,jpg}"),
           "missing (and color/ has " + std::to_string(colors.size()) + " images for " + std::to_string(depths.size()) + " depth frames)");
    color_file = colors[frame];
  }
  cap.depth = read_depth(depth_file, cap.camera);
  cap.color = read_color(color_file, cap.camera);
  return cap;
}

void write_capture(const std::string& dir, const Capture& capture, int frame) {
  const fs::path root(dir);
  const auto& cam = capture.camera;
  if (cam.width <= 0 || cam.height <= 0) fail(root, "capture to write has no size");
  if (capture.color.width != cam.width || capture.color.height != cam.height || capture.depth.width != cam.width ||
      capture.depth.height != cam.height)
    fail(root, "capture to write has images whose size differs from its intrinsics");
  std::error_code ec;
  fs::create_directories(root / "color", ec);
  fs::create_directories(root / "depth", ec);
  if (!fs::is_directory(root / "color") || !fs::is_directory(root / "depth")) fail(root, "cannot create the capture folders");

  nlohmann::json j;
  j["width"] = cam.width;
  j["height"] = cam.height;
  j["intrinsic_matrix"] = {cam.fx, 0.0, 0.0, 0.0, cam.fy, 0.0, cam.cx, cam.cy, 1.0};
  j["depth_scale"] = capture.depth_scale;
  if (capture.depth_focal_px > 0) j["depth_focal_px"] = capture.depth_focal_px;
  write_text_atomically((root / "camera_intrinsic.json").string(), j.dump(2) + "\n");

  dlib::array2d<dlib::rgb_pixel> color(cam.height, cam.width);
  dlib::array2d<uint16_t> depth(cam.height, cam.width);
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      const Rgb& c = capture.color(x, y);
      color[y][x] = dlib::rgb_pixel(c.r, c.g, c.b);
      depth[y][x] = capture.depth(x, y);
    }
  const fs::path color_file = root / "color" / (frame_name(frame) + ".png");
  const fs::path depth_file = root / "depth" / (frame_name(frame) + ".png");
  write_atomically(color_file.string(), [&](const std::string& temporary) { dlib::save_png(color, temporary); });
  write_atomically(depth_file.string(), [&](const std::string& temporary) { dlib::save_png(depth, temporary); });
}

void clear_capture(const std::string& dir) {
  const fs::path root(dir);
  std::error_code ec;
  if (!fs::exists(root, ec)) return;
  if (!fs::is_directory(root, ec)) fail(root, "not a folder (the capture folder to write)");
  remove_output((root / "camera_intrinsic.json").string());
  for (const auto& [sub, exts] :
       {std::pair<const char*, std::vector<std::string>>{"color", {".png", ".jpg", ".jpeg"}}, {"depth", {".png"}}})
    if (fs::is_directory(root / sub, ec))
      for (const fs::path& file : list_files(root / sub, exts)) remove_output(file.string());
}

}  // namespace facereg
