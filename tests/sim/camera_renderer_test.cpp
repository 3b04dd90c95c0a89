// CameraRenderer on the follower robot: every camera renders a real image (not constant), the head camera
// sees the table, the images follow the robot's posture, the rows come out top first, and wrong names, sizes
// and buffers are refused. Prints the render time per image (a figure, not an assertion). Set
// AIREC_SAVE_RENDERS=DIR to write each image as a PPM there to look at.
#include "airec/sim/camera_renderer.hpp"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <array>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace airec::sim {
namespace {

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};

using Image = std::vector<std::uint8_t>;

class CameraRendererTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string path = std::string(AIREC_MODELS_DIR) + "/follower_robot.xml";
    std::array<char, 1024> error{};
    model_.reset(mj_loadXML(path.c_str(), nullptr, error.data(), static_cast<int>(error.size())));
    ASSERT_TRUE(model_) << error.data();
    data_.reset(mj_makeData(model_.get()));
    const int key = mj_name2id(model_.get(), mjOBJ_KEY, "pregrasp");
    ASSERT_GE(key, 0);
    mj_resetDataKeyframe(model_.get(), data_.get(), key);
    mj_forward(model_.get(), data_.get());
  }

  void set_joint(const char* joint, double value) {
    const int j = mj_name2id(model_.get(), mjOBJ_JOINT, joint);
    ASSERT_GE(j, 0) << joint;
    data_->qpos[model_->jnt_qposadr[j]] = value;
    mj_forward(model_.get(), data_.get());
  }

  Image render(CameraRenderer& renderer, const char* camera) {
    Image rgb(renderer.image_bytes());
    renderer.render(*data_, camera, rgb);
    save(renderer, camera, rgb);
    return rgb;
  }

  static void save(const CameraRenderer& renderer, const std::string& camera, const Image& rgb) {
    const char* dir = std::getenv("AIREC_SAVE_RENDERS");
    if (!dir) return;
    const std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    std::ofstream out(std::string(dir) + "/" + name + "_" + camera + ".ppm", std::ios::binary);
    out << "P6\n" << renderer.size().width_px << " " << renderer.size().height_px << "\n255\n";
    out.write(reinterpret_cast<const char*>(rgb.data()), static_cast<std::streamsize>(rgb.size()));
  }

  std::unique_ptr<mjModel, ModelDeleter> model_;
  std::unique_ptr<mjData, DataDeleter> data_;
};

double variance(const Image& rgb) {
  double sum = 0.0, sum2 = 0.0;
  for (std::uint8_t c : rgb) {
    sum += c;
    sum2 += static_cast<double>(c) * c;
  }
  const double n = static_cast<double>(rgb.size());
  return sum2 / n - (sum / n) * (sum / n);
}

// The table is brown (0.55, 0.35, 0.18): lit, its pixels keep red > green > blue with clear steps; the grey
// floor and robot (r = g = b) and the red box (g = b) do not.
bool is_table_brown(const std::uint8_t* px) {
  return px[0] > px[1] + 20 && px[1] > px[2] + 15;
}

double fraction_where(const Image& rgb, bool (*pred)(const std::uint8_t*), std::size_t row_begin,
                      std::size_t row_end, std::size_t width) {
  std::size_t hits = 0;
  for (std::size_t r = row_begin; r < row_end; ++r)
    for (std::size_t c = 0; c < width; ++c) hits += pred(&rgb[3 * (r * width + c)]);
  return static_cast<double>(hits) / static_cast<double>((row_end - row_begin) * width);
}

double mean_abs_difference(const Image& a, const Image& b) {
  double sum = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) sum += std::abs(static_cast<int>(a[i]) - static_cast<int>(b[i]));
  return sum / static_cast<double>(a.size());
}

TEST_F(CameraRendererTest, EveryCameraRendersARealImage) {
  CameraRenderer renderer(*model_);
  EXPECT_EQ(renderer.size().height_px, 240);
  EXPECT_EQ(renderer.size().width_px, 320);
  ASSERT_EQ(renderer.image_bytes(), 240u * 320u * 3u);
  for (const char* camera : {"head", "left_wrist", "right_wrist"}) {
    const Image rgb = render(renderer, camera);
    // A constant image has variance 0; a rendered scene with floor, table and robot has hundreds.
    EXPECT_GT(variance(rgb), 100.0) << camera;
  }
}

TEST_F(CameraRendererTest, HeadCameraSeesTheTableInTheLowerPartOfTheImage) {
  CameraRenderer renderer(*model_);
  const Image rgb = render(renderer, "head");
  const std::size_t h = 240, w = 320;
  const double whole = fraction_where(rgb, is_table_brown, 0, h, w);
  std::printf("head camera: table covers %.0f %% of the image\n", 100.0 * whole);
  EXPECT_GT(whole, 0.10) << "the head, tilted down, looks at the table";
  // Looking down and forward, the table's near part is in the lower half of the image (top row first).
  EXPECT_GT(fraction_where(rgb, is_table_brown, h / 2, h, w), 0.05);
  // Looking up at the ceiling (tilt -0.5 rad: 29 degrees up, fovy 70): no table in view.
  set_joint("head_tilt", -0.5);
  const Image up = render(renderer, "head");
  EXPECT_LT(fraction_where(up, is_table_brown, 0, h, w), 0.01);
}

TEST_F(CameraRendererTest, ImagesFollowThePosture) {
  CameraRenderer renderer(*model_);
  const Image head_a = render(renderer, "head");
  const Image wrist_a = render(renderer, "left_wrist");
  set_joint("head_pan", 0.6);
  set_joint("left_joint1", -0.9);
  const Image head_b = render(renderer, "head");
  const Image wrist_b = render(renderer, "left_wrist");
  EXPECT_GT(mean_abs_difference(head_a, head_b), 5.0);
  EXPECT_GT(mean_abs_difference(wrist_a, wrist_b), 5.0);
  // The same state renders the same image (software rendering is deterministic).
  set_joint("head_pan", 0.0);
  set_joint("left_joint1", -0.6);
  EXPECT_EQ(render(renderer, "head"), head_a);
}

TEST_F(CameraRendererTest, RowsComeOutTopFirst) {
  // The head camera level (tilt 0) sees the floor below the horizon and the empty sky above it: the bottom
  // rows are the floor's grey, the top rows MuJoCo's black background. If the rows were bottom first it would
  // be the other way round.
  set_joint("head_tilt", 0.0);
  CameraRenderer renderer(*model_);
  const Image rgb = render(renderer, "head");
  auto row_brightness = [&](std::size_t r) {
    double sum = 0.0;
    for (std::size_t i = 0; i < 320 * 3; ++i) sum += rgb[r * 320 * 3 + i];
    return sum / (320 * 3);
  };
  EXPECT_LT(row_brightness(2), 30.0) << "top: background";
  EXPECT_GT(row_brightness(237), 60.0) << "bottom: floor";
}

TEST_F(CameraRendererTest, ResolutionIsConfigurableUpToTheOffscreenBuffer) {
  CameraRenderer large(*model_, {480, 640});
  EXPECT_GT(variance(render(large, "head")), 100.0);
  CameraRenderer small(*model_, {96, 128});
  EXPECT_GT(variance(render(small, "head")), 100.0);
  EXPECT_THROW(CameraRenderer(*model_, {481, 640}), std::invalid_argument);
  EXPECT_THROW(CameraRenderer(*model_, {240, 641}), std::invalid_argument);
  EXPECT_THROW(CameraRenderer(*model_, {0, 320}), std::invalid_argument);
}

TEST_F(CameraRendererTest, RefusesAnUnknownCameraAndAWrongBuffer) {
  CameraRenderer renderer(*model_);
  Image rgb(renderer.image_bytes());
  EXPECT_THROW(renderer.render(*data_, "tail", rgb), std::invalid_argument);
  EXPECT_THROW(renderer.camera_id("tail"), std::invalid_argument);
  EXPECT_THROW(renderer.render(*data_, model_->ncam, rgb), std::invalid_argument);
  Image short_buffer(renderer.image_bytes() - 1);
  EXPECT_THROW(renderer.render(*data_, "head", short_buffer), std::invalid_argument);
  try {
    renderer.render(*data_, "tail", rgb);
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'tail'"), std::string::npos) << e.what();
  }
}

TEST_F(CameraRendererTest, PrintsTheRenderTimePerImage) {
  for (const ImageSize size : {ImageSize{240, 320}, ImageSize{480, 640}}) {
    CameraRenderer renderer(*model_, size);
    Image rgb(renderer.image_bytes());
    renderer.render(*data_, "head", rgb);  // first render warms up Mesa's shader cache
    constexpr int kImages = 30;
    const auto start = std::chrono::steady_clock::now();
    for (int i = 0; i < kImages; ++i) {
      for (const char* camera : {"head", "left_wrist", "right_wrist"}) renderer.render(*data_, camera, rgb);
    }
    const double per_image_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count() /
        (3 * kImages);
    std::printf("render %d x %d: %.2f ms per image (%d images, 3 cameras, OSMesa)\n", size.height_px,
                size.width_px, per_image_ms, 3 * kImages);
  }
}

}  // namespace
}  // namespace airec::sim
