// The camera payload decoders (host/src/camera/frame_decoder): YUYV against the BT.601 formula on known and
// random pixels, MJPEG against JPEGs libjpeg-turbo encodes here, refusals of short and corrupt payloads, and
// the crop/resize to the recording's size.
#include "camera/frame_decoder.hpp"

#include <gtest/gtest.h>
#include <turbojpeg.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <random>
#include <vector>

namespace airec::host::camera {
namespace {

using Bytes = std::vector<std::uint8_t>;

// The BT.601 limited-range equations in floating point, independent of the converter's fixed point.
Rgb reference_rgb(int y, int cb, int cr) {
  const auto clamp = [](double v) {
    return static_cast<std::uint8_t>(std::lround(v < 0 ? 0 : (v > 255 ? 255 : v)));
  };
  const double c = 255.0 / 219.0 * (y - 16), d = 255.0 / 224.0 * (cb - 128), e = 255.0 / 224.0 * (cr - 128);
  return Rgb{clamp(c + 1.402 * e), clamp(c - 0.344136 * d - 0.714136 * e), clamp(c + 1.772 * d)};
}

void expect_near(Rgb got, Rgb want, int tolerance, const char* what) {
  EXPECT_NEAR(got.r, want.r, tolerance) << what;
  EXPECT_NEAR(got.g, want.g, tolerance) << what;
  EXPECT_NEAR(got.b, want.b, tolerance) << what;
}

TEST(YuyvToRgb, KnownColours) {
  expect_near(ycbcr_to_rgb(16, 128, 128), Rgb{0, 0, 0}, 0, "black");
  expect_near(ycbcr_to_rgb(235, 128, 128), Rgb{255, 255, 255}, 0, "white");
  // 75 % colour bars in BT.601 limited range: red, green, blue.
  expect_near(ycbcr_to_rgb(65, 100, 212), Rgb{191, 0, 0}, 2, "75% red");
  expect_near(ycbcr_to_rgb(112, 72, 58), Rgb{0, 191, 0}, 2, "75% green");
  expect_near(ycbcr_to_rgb(35, 212, 114), Rgb{0, 0, 191}, 2, "75% blue");
  // Out-of-range codes clamp instead of wrapping.
  expect_near(ycbcr_to_rgb(0, 128, 128), Rgb{0, 0, 0}, 0, "below black");
  expect_near(ycbcr_to_rgb(255, 128, 128), Rgb{255, 255, 255}, 0, "above white");
}

TEST(YuyvToRgb, MatchesTheFloatingPointEquationsEverywhere) {
  std::mt19937 rng(7);
  for (int i = 0; i < 20000; ++i) {
    const int y = static_cast<int>(rng() % 256), cb = static_cast<int>(rng() % 256),
              cr = static_cast<int>(rng() % 256);
    const Rgb got = ycbcr_to_rgb(static_cast<std::uint8_t>(y), static_cast<std::uint8_t>(cb),
                                 static_cast<std::uint8_t>(cr));
    const Rgb want = reference_rgb(y, cb, cr);
    ASSERT_LE(std::abs(got.r - want.r), 1) << y << " " << cb << " " << cr;
    ASSERT_LE(std::abs(got.g - want.g), 1) << y << " " << cb << " " << cr;
    ASSERT_LE(std::abs(got.b - want.b), 1) << y << " " << cb << " " << cr;
  }
}

TEST(YuyvToRgb, MacropixelsSharedChromaAndPaddedRows) {
  const int w = 4, h = 2, stride = 12;  // 8 bytes of pixels + 4 of padding per row
  Bytes yuyv(stride * h, 0xEE);         // the padding is garbage the converter must skip
  // Row 0: Y0=16 Y1=235 sharing neutral chroma; Y2=Y3=81 with red chroma. Row 1: all mid grey.
  const std::uint8_t row0[8] = {16, 128, 235, 128, 81, 90, 81, 240};
  const std::uint8_t row1[8] = {126, 128, 126, 128, 126, 128, 126, 128};
  std::copy(row0, row0 + 8, yuyv.begin());
  std::copy(row1, row1 + 8, yuyv.begin() + stride);
  Bytes rgb(w * h * 3, 0);
  ASSERT_EQ(yuyv_to_rgb(yuyv, w, h, stride, rgb), DecodeStatus::kOk);
  const auto px = [&](int x, int y) {
    const std::size_t i = static_cast<std::size_t>((y * w + x) * 3);
    return Rgb{rgb[i], rgb[i + 1], rgb[i + 2]};
  };
  expect_near(px(0, 0), Rgb{0, 0, 0}, 0, "Y0 of the first pair");
  expect_near(px(1, 0), Rgb{255, 255, 255}, 0, "Y1 of the first pair: same chroma, its own luma");
  expect_near(px(2, 0), reference_rgb(81, 90, 240), 1, "second pair");
  expect_near(px(3, 0), reference_rgb(81, 90, 240), 1, "second pair");
  for (int x = 0; x < w; ++x)
    expect_near(px(x, 1), reference_rgb(126, 128, 128), 1, "row 1 after the padding");
}

TEST(YuyvToRgb, RefusesShortPayloadsAndImpossibleSizesWithoutWriting) {
  const int w = 8, h = 4;
  Bytes rgb(w * h * 3, 0xAB);
  const Bytes whole(w * h * 2, 128);
  const Bytes short_one(whole.begin(), whole.end() - 1);
  EXPECT_EQ(yuyv_to_rgb(short_one, w, h, 2 * w, rgb), DecodeStatus::kShortPayload);
  EXPECT_EQ(yuyv_to_rgb({}, w, h, 2 * w, rgb), DecodeStatus::kShortPayload);
  EXPECT_EQ(yuyv_to_rgb(whole, 7, h, 2 * w, rgb), DecodeStatus::kBadGeometry);  // odd width
  EXPECT_EQ(yuyv_to_rgb(whole, w, h, 2 * w - 2, rgb), DecodeStatus::kBadGeometry);
  EXPECT_EQ(yuyv_to_rgb(whole, w, 0, 2 * w, rgb), DecodeStatus::kBadGeometry);
  for (std::uint8_t b : rgb) ASSERT_EQ(b, 0xAB) << "a refused payload wrote into the image";
  Bytes small(w * h * 3 - 1);
  EXPECT_EQ(yuyv_to_rgb(whole, w, h, 2 * w, small), DecodeStatus::kOutputTooSmall);
  // The last row needs no padding after it.
  const Bytes padded_but_last(static_cast<std::size_t>(20 * (h - 1) + 2 * w), 128);
  EXPECT_EQ(yuyv_to_rgb(padded_but_last, w, h, 20, rgb), DecodeStatus::kOk);
}

TEST(YuyvToRgb, FrameDecoderUsesTheNegotiatedStride) {
  FrameDecoder d(PixelFormat::kYuyv, 4, 2, 12);
  Bytes yuyv(24, 0xEE);
  for (int r = 0; r < 2; ++r)
    for (int i = 0; i < 8; ++i) yuyv[static_cast<std::size_t>(r * 12 + i)] = i % 2 ? 128 : 235;
  Bytes rgb(d.rgb_bytes());
  ASSERT_EQ(d.decode(yuyv, rgb), DecodeStatus::kOk);
  for (std::uint8_t b : rgb) EXPECT_EQ(b, 255);
  EXPECT_EQ(d.decode(Bytes(yuyv.begin(), yuyv.end() - 5), rgb), DecodeStatus::kShortPayload);
}

// A test image with edges and gradients: what a JPEG round trip could get wrong (colour order, rows,
// offsets).
Bytes test_image(int w, int h) {
  Bytes rgb(static_cast<std::size_t>(w * h * 3));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      std::uint8_t* p = &rgb[static_cast<std::size_t>((y * w + x) * 3)];
      p[0] = static_cast<std::uint8_t>(x * 255 / (w - 1));
      p[1] = static_cast<std::uint8_t>(y * 255 / (h - 1));
      p[2] = (x / 16 + y / 16) % 2 ? 200 : 40;
    }
  return rgb;
}

Bytes encode_jpeg(const Bytes& rgb, int w, int h, int subsampling, int quality) {
  tjhandle tj = tjInitCompress();
  unsigned char* jpeg = nullptr;
  unsigned long size = 0;
  const int r = tjCompress2(tj, rgb.data(), w, w * 3, h, TJPF_RGB, &jpeg, &size, subsampling, quality, 0);
  EXPECT_EQ(r, 0) << tjGetErrorStr2(tj);
  Bytes out(jpeg, jpeg + size);
  tjFree(jpeg);
  tjDestroy(tj);
  return out;
}

TEST(MjpegDecode, RoundTripWithinTolerance) {
  const int w = 96, h = 64;
  const Bytes image = test_image(w, h);
  for (const int sampling : {TJSAMP_444, TJSAMP_422}) {  // UVC cameras send 4:2:2
    const Bytes jpeg = encode_jpeg(image, w, h, sampling, 95);
    FrameDecoder d(PixelFormat::kMjpeg, w, h, 0);
    Bytes rgb(d.rgb_bytes(), 0);
    ASSERT_EQ(d.decode(jpeg, rgb), DecodeStatus::kOk);
    double sum = 0;
    int worst = 0;
    for (std::size_t i = 0; i < rgb.size(); ++i) {
      const int e = std::abs(rgb[i] - image[i]);
      sum += e;
      worst = std::max(worst, e);
    }
    const double mean = sum / static_cast<double>(rgb.size());
    // Quality 95: a mean error of a few levels; the checkerboard's edges (and 4:2:2 chroma) cost the maximum.
    EXPECT_LT(mean, 3.0) << "subsampling " << sampling;
    EXPECT_LT(worst, 100) << "subsampling " << sampling;
    // Channel order: the red gradient runs along x, green along y.
    EXPECT_LT(rgb[0], 30);
    EXPECT_GT(rgb[static_cast<std::size_t>((w - 1) * 3)], 225);
    EXPECT_GT(rgb[static_cast<std::size_t>(((h - 1) * w) * 3 + 1)], 225);
  }
}

TEST(MjpegDecode, RefusesCorruptTruncatedAndWrongSizedJpegs) {
  const int w = 64, h = 48;
  const Bytes jpeg = encode_jpeg(test_image(w, h), w, h, TJSAMP_422, 90);
  FrameDecoder d(PixelFormat::kMjpeg, w, h, 0);
  Bytes rgb(d.rgb_bytes());
  EXPECT_EQ(d.decode({}, rgb), DecodeStatus::kBadJpeg);
  EXPECT_EQ(d.decode(Bytes(3, 0xFF), rgb), DecodeStatus::kBadJpeg);
  std::mt19937 rng(3);
  Bytes noise(4000);
  for (auto& b : noise) b = static_cast<std::uint8_t>(rng());
  EXPECT_EQ(d.decode(noise, rgb), DecodeStatus::kBadJpeg);
  // A frame cut off in its entropy data: libjpeg would warn and fill grey; that is a corrupt frame.
  EXPECT_EQ(d.decode(Bytes(jpeg.begin(), jpeg.begin() + static_cast<long>(jpeg.size() / 2)), rgb),
            DecodeStatus::kBadJpeg);
  // Cut inside the header (before and after the frame size), or after it with no image data: at 150 bytes
  // libjpeg-turbo 2.1.5 reads the header "successfully" without a size.
  for (const long cut : {20L, 150L, 200L, 300L})
    EXPECT_EQ(d.decode(Bytes(jpeg.begin(), jpeg.begin() + cut), rgb), DecodeStatus::kBadJpeg) << cut;
  const Bytes other = encode_jpeg(test_image(32, 48), 32, 48, TJSAMP_422, 90);
  EXPECT_EQ(d.decode(other, rgb), DecodeStatus::kWrongJpegSize);
  Bytes small(d.rgb_bytes() - 1);
  EXPECT_EQ(d.decode(jpeg, small), DecodeStatus::kOutputTooSmall);
  // And the decoder still works after all that.
  EXPECT_EQ(d.decode(jpeg, rgb), DecodeStatus::kOk);
}

// Each source pixel's colour says where it was: r = x, g = y.
Bytes coordinate_image(int w, int h) {
  Bytes rgb(static_cast<std::size_t>(w * h * 3), 7);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      rgb[static_cast<std::size_t>((y * w + x) * 3)] = static_cast<std::uint8_t>(x);
      rgb[static_cast<std::size_t>((y * w + x) * 3 + 1)] = static_cast<std::uint8_t>(y);
    }
  return rgb;
}

TEST(CropResize, WiderSourceIsCroppedAtTheSidesThenSampled) {
  const Bytes src = coordinate_image(16, 8);  // 2:1 into 1:1: the centre 8 x 8 (columns 4..11)
  Bytes dst(4 * 4 * 3, 0);
  crop_resize_rgb(src, 16, 8, dst, 4, 4);
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 4; ++x) {
      EXPECT_EQ(dst[static_cast<std::size_t>((y * 4 + x) * 3)], 4 + 2 * x + 1) << x << "," << y;
      EXPECT_EQ(dst[static_cast<std::size_t>((y * 4 + x) * 3 + 1)], 2 * y + 1) << x << "," << y;
      EXPECT_EQ(dst[static_cast<std::size_t>((y * 4 + x) * 3 + 2)], 7);
    }
}

TEST(CropResize, TallerSourceIsCroppedTopAndBottomAndEqualSizesCopy) {
  const Bytes src = coordinate_image(6, 12);  // 1:2 into 3:2 (6 x 4 crop: rows 4..7), half size
  Bytes dst(3 * 2 * 3, 0);
  crop_resize_rgb(src, 6, 12, dst, 3, 2);
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 3; ++x) {
      EXPECT_EQ(dst[static_cast<std::size_t>((y * 3 + x) * 3)], 2 * x + 1);
      EXPECT_EQ(dst[static_cast<std::size_t>((y * 3 + x) * 3 + 1)], 4 + 2 * y + 1);
    }
  Bytes same(src.size(), 0);
  crop_resize_rgb(src, 6, 12, same, 6, 12);
  EXPECT_EQ(same, src);
  // 640 x 480 → 320 x 240 (the recording's default): every other pixel, no crop.
  const Bytes big = coordinate_image(200, 150);
  Bytes half(100 * 75 * 3);
  crop_resize_rgb(big, 200, 150, half, 100, 75);
  EXPECT_EQ(half[0], 1);
  EXPECT_EQ(half[(74 * 100 + 99) * 3], 199);
  EXPECT_EQ(half[(74 * 100 + 99) * 3 + 1], 149);
}

TEST(CropResize, RegionOfASideBySideFrame) {
  // A ZED-like side-by-side frame 16 x 4: the left eye is columns 0..7; into 4 x 2 (its own aspect ratio).
  const Bytes src = coordinate_image(16, 4);
  Bytes dst(4 * 2 * 3, 0);
  crop_resize_rgb(src, 16, 4, PixelRegion{0, 0, 8, 4}, dst, 4, 2);
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 4; ++x) {
      EXPECT_EQ(dst[static_cast<std::size_t>((y * 4 + x) * 3)],
                2 * x + 1);  // never a right-eye column (8..15)
      EXPECT_EQ(dst[static_cast<std::size_t>((y * 4 + x) * 3 + 1)], 2 * y + 1);
    }
  // The right eye, offset by 8 columns.
  crop_resize_rgb(src, 16, 4, PixelRegion{8, 0, 8, 4}, dst, 4, 2);
  EXPECT_EQ(dst[0], 9);
  // A region that does not fit is refused (nothing written).
  Bytes untouched(4 * 2 * 3, 0xAB);
  crop_resize_rgb(src, 16, 4, PixelRegion{9, 0, 8, 4}, untouched, 4, 2);
  EXPECT_EQ(untouched, Bytes(4 * 2 * 3, 0xAB));
  EXPECT_TRUE(region_fits(PixelRegion{8, 0, 8, 4}, 16, 4));
  EXPECT_FALSE(region_fits(PixelRegion{0, 0, 0, 4}, 16, 4));
  EXPECT_FALSE(region_fits(PixelRegion{-1, 0, 8, 4}, 16, 4));
}

}  // namespace
}  // namespace airec::host::camera
