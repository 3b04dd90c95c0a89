// The gravity calibration's measurements (`airec calib capture` writes them, `calib fit` / `calib validate`
// read them): one row per pose and approach direction, the arm held still there, the joint torques averaged
// over a window. The CSV format is docs/calibration.md's ("Gravity samples, CSV"):
//
//     pose,direction,q_<joint>...,tau_<joint>...[,temperature_<joint>...]
//
// with the joint names of the URDF's chain (urdf_arm_loader.hpp), q in rad, tau in N.m (the torque the
// joint's servos apply, in the joint's positive sense), direction +1 when the pose was approached with
// increasing joint angles and -1 otherwise, temperature in degC (optional, reported only). `current_<joint>`
// columns in A may stand in for `tau_<joint>` when the reader is given a torque constant per joint. Lines
// starting with '#' are comments (capture writes its provenance there). Outside bytes: every field is
// checked, and a bad one is refused with file, line and column.
#pragma once

#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace airec::host {

struct GravitySample {
  int pose = 0;       // index in the capture's pose set (two rows, one per direction, share it)
  int direction = 1;  // +1: approached with increasing joint angles, -1: decreasing
  std::vector<double> q_rad;
  std::vector<double> tau_Nm;
  std::vector<double> temperature_degC;  // empty when the file has none
};

struct GravitySampleSet {
  std::vector<std::string> joint_names;  // chain order, as in the URDF
  std::vector<std::string> comments;     // the file's '#' lines, without the '#'
  std::vector<GravitySample> samples;
};

// A CSV that cannot be read: what() is "<file>:<line>:<column>: <reason>" (column 1-based, in fields).
class GravitySampleError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct GravitySampleReadOptions {
  // The URDF chain's joint names: every one must have its q_ and tau_ (or current_) column, and no column
  // may name another joint. Empty: the joints are taken from the q_ columns in file order.
  std::vector<std::string> expected_joints;
  // N.m per A for each joint (same order): lets current_<joint> columns stand in for tau_<joint>. Empty:
  // current_ columns are refused with a message saying how to give the torque constants.
  std::vector<double> torque_constant_Nm_per_A;
};

// Throws GravitySampleError. Refuses: no header, a duplicate or unknown column, a missing joint column, a
// row with too few or too many fields, a field that is not a finite number, a direction other than +-1, a
// pose index that is negative or repeated with the same direction.
GravitySampleSet parse_gravity_samples(const std::string& csv_text, const std::string& source_name,
                                       const GravitySampleReadOptions& options = {});
GravitySampleSet load_gravity_samples(const std::string& path, const GravitySampleReadOptions& options = {});

// The CSV text: the comments, the header (tau_ columns; temperature_ columns if any sample has them), then
// the rows, numbers with 9 significant digits (q, tau) so that a written set reads back the same to 1e-9.
std::string gravity_samples_csv(const GravitySampleSet& set);
// Appends one row to an open CSV file (capture writes each as it is measured, so nothing is lost when it
// stops); writes the header first if the file is empty.
void append_gravity_sample(const std::string& path, const GravitySampleSet& header_source,
                           const GravitySample& sample);
void save_gravity_samples(const GravitySampleSet& set, const std::string& path);

}  // namespace airec::host
