// Writes the starting corpus of each fuzz target: encoder output of every format (and the real
// TREK1000 captures, copied by run.sh). Usage: make_seeds OUT_DIR  -> OUT_DIR/<target>/seed_*.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "drivers/parsers/witmotion_parser.h"
#include "drivers/sim/sc_ahrs_encoder.h"
#include "drivers/sim/trek1000_encoder.h"

namespace fs = std::filesystem;
using namespace uwbfuse::drivers;

namespace {

void write(const fs::path& dir, int n, const std::string& bytes) {
  fs::create_directories(dir);
  std::ofstream(dir / ("seed_" + std::to_string(n)), std::ios::binary) << bytes;
}

std::string bytes(const auto& a) { return std::string(a.begin(), a.end()); }

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_seeds OUT_DIR\n");
    return 2;
  }
  const fs::path out = argv[1];

  // TREK1000: corrected, raw and anchor-to-anchor lines, 4- and 8-anchor layouts.
  for (int s = 0; s < 3; ++s) {
    std::string text;
    for (int i = 0; i < 4; ++i) {
      RangeReport r;
      r.n = s == 2 ? 8 : 4;
      for (int k = 0; k < r.n; ++k) r.ranges[k] = {"A" + std::to_string(k), 0.5 + 0.37 * k + 0.01 * i};
      r.raw = (i % 2 == 1);
      auto line = sim::make_trek1000_line(r, static_cast<std::uint16_t>(i / 2), 7, 10511403u + 100u * i, s);
      if (s == 1 && i == 3) line.kind = 'a';
      char buf[sim::kMaxTrek1000Line];
      text.append(buf, sim::encode_trek1000_line(line, buf, sizeof buf));
    }
    write(out / "trek1000", s, text);
  }

  // SC-AHRS-100D2: a few frames, one preceded by noise.
  {
    std::string text = "\x01\xA5\x5A";
    for (int i = 0; i < 3; ++i) {
      sim::ScAhrsSample x;
      x.acc = {0.1 * i, -0.2, 9.81};
      x.gyro = {0.01, 0.02 * i, -0.03};
      x.millis = 123456u + 10u * i;
      text += bytes(sim::encode_sc_ahrs_frame(x));
    }
    write(out / "sc_ahrs", 0, text);
  }

  // WitMotion: samples with and without chip time, quaternion, an unknown type.
  {
    std::string a, b;
    for (int i = 0; i < 3; ++i) {
      a += bytes(witmotion::encode_time_frame(24, 5, 17, 13, 45, 30 + i, 10 * i));
      a += bytes(witmotion::encode_frame(0x51, {static_cast<std::int16_t>(100 * i), -200, 2048, 3000}));
      a += bytes(witmotion::encode_frame(0x52, {10, static_cast<std::int16_t>(-20 * i), 30, 0}));
      a += bytes(witmotion::encode_frame(0x53, {1000, 2000, -3000, 0}));
      b += bytes(witmotion::encode_frame(0x51, {1, 2, 3, 4}));
      b += bytes(witmotion::encode_frame(0x52, {5, 6, 7, 8}));
      b += bytes(witmotion::encode_frame(0x59, {32767, 0, 0, 0}));
      b += bytes(witmotion::encode_frame(0x54, {9, 9, 9, 9}));
    }
    write(out / "witmotion", 0, a);
    write(out / "witmotion", 1, b);
  }

  // DWM1001: a shell session with lec, then les and lep output.
  write(out / "dwm1001", 0,
        "\r\nDWM1001 TWR Real Time Location System\r\n\r\nHelp      :  ? or help\r\n\r\ndwm> lec\r\n"
        "DIST,4,AN0,0E15,1.75,4.55,2.33,1.61,AN1,1516,0.00,4.55,2.20,2.15,AN2,41B1,1.75,0.00,2.20,4.23,AN3,089F,"
        "0.00,0.00,2.20,4.37,POS,1.49,4.02,0.78,59\r\n"
        "dwm> DIST,2,AN0,0E15,1.75,4.55,2.33,1.61,AN1,1516,0.00,4.55,2.20,2.15\r\n");
  write(out / "dwm1001", 1,
        "022E[7.94,8.03,0.00]=3.38 9280[7.95,0.00,0.00]=5.49 DCAE[0.00,8.03,0.00]=7.73 le_us=3082 "
        "est[6.97,5.17,-1.77,53]\r\nPOS,7.10,5.24,-2.03,53\r\n");

  // Raw TWR: single- and double-sided, decimal and hex, across the 40-bit wrap.
  write(out / "raw_twr", 0,
        "# tag T0\r\ntwr,T0,A1,123456789,987654321311,987718218911,187354815\n"
        "twr,T0,A2,0xfffffffc18,0xfffffffffb,0x3cf0b7b,0x3cf1100,0x5cf0b7b,0x5cf1100\n");
  // ... with the receive-diagnostics tail (PRF 64 and 16 MHz, decimal and hex registers).
  write(out / "raw_twr", 1,
        "twr,T0,A12,123456789,987654321311,987718218911,187354815,rxdiag,64,14563,14297,7811,7260,230\n"
        "twr,T0,A2,0xfffffffc18,0xfffffffffb,0x3cf0b7b,0x3cf1100,0x5cf0b7b,0x5cf1100,rxdiag,16,0x38e3,0x37d9,0x1e83,"
        "0x1c5c,0xe6\n");

  // JSONL recording lines of every type.
  write(out / "jsonl", 0,
        "{\"type\":\"anchor\",\"id\":\"A0\",\"x\":0.0,\"y\":0.0,\"z\":0.3}\n"
        "{\"type\":\"range\",\"t\":12.345,\"tag\":\"T0\",\"anchor\":\"A0\",\"d\":1.234,\"rssi\":-80.5,\"fp_rssi\":-82.25}\n"
        "{\"type\":\"range\",\"t\":12.345,\"tag\":\"T0\",\"anchor\":\"A1\",\"d\":0.9}\n"
        "{\"type\":\"imu\",\"t\":12.350,\"tag\":\"T0\",\"ax\":0.1,\"ay\":0.0,\"az\":9.8,\"gx\":0.0,\"gy\":0.0,\"gz\":0.01}\n"
        "{\"type\":\"truth\",\"t\":12.3,\"tag\":\"T0\",\"x\":0.9,\"y\":0.9,\"z\":0.3}\n");
  return 0;
}
