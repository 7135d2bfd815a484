#include "drivers/recording/jsonl_writer.h"

#include <charconv>
#include <cmath>
#include <cstdio>

namespace uwbfuse::drivers {
namespace {

template <class... Ts>
struct Overloaded : Ts... {
  using Ts::operator()...;
};
template <class... Ts>
Overloaded(Ts...) -> Overloaded<Ts...>;

void put_number(std::string& out, double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);   // shortest round-trip form
  out.append(buf, r.ptr);
}

void put_string(std::string& out, const std::string& s) {
  out += '"';
  for (char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (u < 0x20) {
      char esc[8];
      std::snprintf(esc, sizeof esc, "\\u%04x", u);
      out += esc;
    } else {
      out += c;
    }
  }
  out += '"';
}

void field(std::string& out, const char* key, double v) {
  out += ",\"";
  out += key;
  out += "\":";
  put_number(out, v);
}

void field(std::string& out, const char* key, const std::string& v) {
  out += ",\"";
  out += key;
  out += "\":";
  put_string(out, v);
}

bool finite(const Vec3& v) { return v.allFinite(); }

}  // namespace

bool format_jsonl(const Measurement& m, std::string& out) {
  return std::visit(
      Overloaded{
          [&](const RangeReport& r) {
            if (!std::isfinite(r.t)) return false;
            for (int i = 0; i < r.n; ++i)
              if (!std::isfinite(r.ranges[i].d)) return false;
            for (int i = 0; i < r.n; ++i) {
              out += "{\"type\":\"range\"";
              field(out, "t", r.t);
              field(out, "tag", r.tag);
              field(out, "anchor", r.ranges[i].anchor);
              field(out, "d", r.ranges[i].d);
              if (std::isfinite(r.ranges[i].rssi)) field(out, "rssi", r.ranges[i].rssi);
              if (std::isfinite(r.ranges[i].fp_rssi)) field(out, "fp_rssi", r.ranges[i].fp_rssi);
              if (r.raw) out += ",\"raw\":true";
              out += "}\n";
            }
            return true;
          },
          [&](const InterAnchorRange& a) {
            if (!std::isfinite(a.t) || !std::isfinite(a.d)) return false;
            out += "{\"type\":\"anchor_range\"";
            field(out, "t", a.t);
            field(out, "from", a.from);
            field(out, "to", a.to);
            field(out, "d", a.d);
            out += "}\n";
            return true;
          },
          [&](const ImuReport& s) {
            if (!std::isfinite(s.t) || !finite(s.acc) || !finite(s.gyro)) return false;
            out += "{\"type\":\"imu\"";
            field(out, "t", s.t);
            field(out, "tag", s.tag);
            field(out, "ax", s.acc.x());
            field(out, "ay", s.acc.y());
            field(out, "az", s.acc.z());
            field(out, "gx", s.gyro.x());
            field(out, "gy", s.gyro.y());
            field(out, "gz", s.gyro.z());
            out += "}\n";
            return true;
          },
          [&](const AnchorPosition& a) {
            if (!finite(a.p)) return false;
            out += "{\"type\":\"anchor\"";
            field(out, "id", a.id);
            field(out, "x", a.p.x());
            field(out, "y", a.p.y());
            field(out, "z", a.p.z());
            out += "}\n";
            return true;
          },
          [&](const TruthPosition& p) {
            if (!std::isfinite(p.t) || !finite(p.p)) return false;
            out += "{\"type\":\"truth\"";
            field(out, "t", p.t);
            field(out, "tag", p.tag);
            field(out, "x", p.p.x());
            field(out, "y", p.p.y());
            field(out, "z", p.p.z());
            out += "}\n";
            return true;
          },
      },
      m);
}

bool JsonlWriter::write(const Measurement& m) {
  buf_.clear();
  if (!format_jsonl(m, buf_)) {
    ++skipped_;
    return false;
  }
  for (char c : buf_) lines_ += (c == '\n');
  out_.write(buf_.data(), static_cast<std::streamsize>(buf_.size()));
  return static_cast<bool>(out_);
}

}  // namespace uwbfuse::drivers
