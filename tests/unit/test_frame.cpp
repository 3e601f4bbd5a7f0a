// Frames of the service protocol: COBS, CRC, resynchronisation.
#include <gtest/gtest.h>

#include <random>

#include "sw/service/codec.hpp"
#include "sw/service/error.hpp"
#include "sw/service/frame.hpp"

using namespace sw::service;

TEST(Cobs, RoundTripsAnyBytesAndNeverEmitsZero) {
  std::mt19937 rng(7);
  for (int len : {0, 1, 2, 253, 254, 255, 256, 508, 1000, 4200}) {
    for (int rep = 0; rep < 5; ++rep) {
      std::string in(static_cast<std::size_t>(len), '\0');
      for (auto& c : in) c = static_cast<char>(rng() % (rep == 0 ? 1 : rep == 1 ? 2 : 256));
      const std::string enc = cobs_encode(in);
      EXPECT_EQ(enc.find('\0'), std::string::npos);
      EXPECT_LE(enc.size(), in.size() + in.size() / 254 + 1);
      const auto dec = cobs_decode(enc);
      ASSERT_TRUE(dec);
      EXPECT_EQ(*dec, in) << len;
    }
  }
}

TEST(FrameReader, ResynchronisesAfterGarbageAndDropsDamagedFrames) {
  Frame a{1, 1, 0, 0x1234, "hello"}, b{1, 33, 0, 7, std::string("\0\0x\0", 4)};
  std::string stream = "\x13\x37garbage" + std::string(1, '\0') + encode_frame(a);
  std::string damaged = encode_frame(b);
  damaged[3] = static_cast<char>(damaged[3] ^ 0x10);
  stream += damaged + encode_frame(b);
  FrameReader r(8192);
  std::vector<Frame> got;
  for (char c : stream) {  // byte by byte, as a UART delivers them
    for (auto& f : r.feed(std::string(1, c))) got.push_back(f);
  }
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].request_id, 0x1234);
  EXPECT_EQ(got[0].payload, "hello");
  EXPECT_EQ(got[1].payload, b.payload);
  EXPECT_EQ(r.dropped(), 2u);  // the garbage and the damaged frame
}

TEST(FrameReader, AnOverlongFrameIsDroppedWholeAndTheNextOneRead) {
  FrameReader r(64);
  std::string big(500, 'x');
  auto frames = r.feed(big + std::string(1, '\0') + encode_frame({1, 2, 0, 9, "ok"}));
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].payload, "ok");
  EXPECT_EQ(r.last_error(), FrameError::kTooLong);
}

TEST(Codec, RefusesPayloadsThatDoNotMatchTheFields) {
  const MessageSpec* m = find_message("upload_chunk");
  ASSERT_TRUE(m);
  const std::string p = encode_fields(m->request, {{"offset", std::uint64_t{4096}}, {"data", std::string("abc")}});
  EXPECT_EQ(p.size(), 4u + 2u + 3u);
  EXPECT_EQ(u(decode_fields(m->request, p), "offset"), 4096u);
  for (std::size_t n = 0; n < p.size(); ++n)
    EXPECT_THROW((void)decode_fields(m->request, p.substr(0, n)), ServiceError) << n;
  EXPECT_THROW((void)decode_fields(m->request, p + "x"), ServiceError);
  EXPECT_THROW((void)encode_fields(m->request, {{"offset", std::uint64_t{1} << 33}, {"data", std::string()}}), ServiceError);
}
