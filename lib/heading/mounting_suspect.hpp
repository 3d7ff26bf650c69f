#pragma once
// Which mounting a sensor really has, when the alignment (alignment.hpp) finds a gross error.
//
// CANDIDATES: the 24 proper right-angle rotations (signed permutation matrices with det +1: the rotation
// group of the cube, generated, not typed) and, when the configured mounting M_c is not one of them
// (e.g. the paper platform's 60° steps), also M_c·E and E·M_c for the 24 E (the chip turned on its board,
// or the board turned on the platform). Candidates closer than 1° to another are counted once.
// SCORE (as ArduPilot's AP_Compass_Calibrator::calculate_orientation, which scores each rotation by the
// variance of the rotated field against the expected one):
//   V(R) = mean_t |r_t − R·h_t|²      h_t: the sensor's calibrated sensor-frame field,
//                                      r_t: the consensus of the others in the platform frame, same time.
// RULE (ArduPilot's anchor): a verdict only when the second best scores at least `ratio` (4) times worse
// than the best, V(second) ≥ 4·V(R*); then the configured mounting is right when it is R*, else R* is
// named. Anything less is ambiguous (a platform that did not turn, an error of ~45° between two
// candidates, an error that is not a right angle) and nothing is named. (ArduPilot accepts its
// configured rotation whenever it scores best, even by a hair; a gross error that no right angle
// explains is then called right. Here it stays undetermined.)
// FROM THE ALIGNMENT ALONE (suspect_mounting_from_alignment): the alignment's rotation Q (v_aligned =
// Q·M_c·h) implies the mounting T = Q·M_c; the score is ‖R − T‖²_F = 2(3 − tr RᵀT), which is V(R)·3/|h|²
// for samples spread evenly over directions. Use it only with an observable alignment.
#include <array>
#include <span>
#include <string>

#include "common/types.hpp"
#include "heading/heading.hpp"

namespace magcal {

// The 24 proper rotations whose entries are 0 and ±1; [0] is the identity.
const std::array<Mat3, 24>& right_angle_rotations();

struct MountingSuspectOptions {
    double ratio = 4.0;        // ArduPilot: best at least 4× better (in variance) than the second
    double same_deg = 1.0;     // a candidate within this of the configured mounting is the configured one
};

struct MountingSuspect {
    bool determined = false;   // the configured mounting scores best, or the best passed the ratio rule
    bool wrong = false;        // determined and the best is not the configured one: use `mounting`
    Mat3 mounting = Mat3::Identity();   // sensor → platform, what the config should say (when wrong)
    double best_rms_uT = kNaN;         // √V of the best and second-best candidate
    double second_rms_uT = kNaN;
    double ratio = 0.0;                 // V(second)/V(best) (a rounding-size floor added to both)
    double change_deg = 0.0;            // rotation angle between the configured and the named mounting
    int samples = 0;
    std::string message;                // for a person: what was found and the config line, or why not
};

// h_sensor[t], r_platform[t]: pairs at the same time (non-finite pairs skipped); configured: M_c.
MountingSuspect suspect_mounting(std::span<const Vec3> h_sensor_uT, std::span<const Vec3> r_platform_uT,
                                 const Mat3& configured, const MountingSuspectOptions& options = {});
MountingSuspect suspect_mounting_from_alignment(const Mat3& alignment_rotation, const Mat3& configured,
                                                const MountingSuspectOptions& options = {});

// The line for the sensor's file (config/README.md `mounting`, read by daemon/core/config.cpp): rows of
// the matrix, integers printed as integers, e.g. "mounting = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]".
std::string mounting_config_line(const Mat3& mounting);

}  // namespace magcal
