/// Coarse registration without landmarks, for captures where dlib finds no face (a head turned
/// beyond ~35 deg, a mouth covered by a tube, taped eyes) or whose landmark pose was refused. The
/// CT face frame is posed facing the camera, then turned over a grid of yaw, pitch and roll; each
/// hypothesis is placed by matching the part of the CT face nearest to the camera with each of
/// the capture's fronts -- its nearest places once things narrower than ~35 mm are opened away, so
/// that a tube's hose or the rims of it the occluder mask (capture/occluders.hpp) left cannot
/// claim the start -- and polished by short ICPs, coarse to fine: every start on a few hundred
/// points, the best on more, the best of those on many. The score is the inlier fraction
/// (residual <= 3 sigma) times the share of the CT forehead and nose the capture's rays confirm
/// rather than contradict: points no hypothesis explains (a tube, tape, a drape) lower every
/// score alike and pull none. When two poses far apart score about equally, the forehead and the nose
/// -- which no occluder covers -- decide: the pose whose forehead and nose the capture's rays
/// confirm rather than contradict wins, if by a clear margin. It proposes a pose only: the fine stage and the verdict decide whether it is
/// the truth, exactly as for a landmark pose. @file
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "facereg/core/types.hpp"
#include "facereg/fine/face_region.hpp"
#include "facereg/fine/fine.hpp"

namespace facereg {

struct SurfaceSearchTurns;

struct SurfaceSearchRound {
  size_t points;   ///< camera points per hypothesis (evenly spaced over the head)
  int iterations;  ///< ICP iterations
  size_t keep;     ///< hypotheses passed to the next round (the last round: compared for ambiguity)
};

struct SurfaceSearchOptions {
  /// Starting turns (deg): yaw about the camera's vertical axis, pitch about its horizontal one,
  /// roll about its optical axis: 11 x 5 x 3 = 165 starts. The face frame (eyes -> forehead) is
  /// tilted against the head's long axis by 20-30 deg on the sample, and the head's tilt to the
  /// camera is unknown, so pitch spans +-40. Every pose within the grid is <= 7.5 / 10 / 10 deg
  /// from a start in each angle, inside the ICP's 25 mm capture range (docs/benchmarks.md has the
  /// envelope this was measured on).
  std::vector<double> yaw_deg = {-75, -60, -45, -30, -15, 0, 15, 30, 45, 60, 75};
  std::vector<double> pitch_deg = {-40, -20, 0, 20, 40};
  std::vector<double> roll_deg = {-20, 0, 20};
  double head_depth_mm = 200;  ///< capture points within this of the 2nd-percentile depth: the head, not the drapes
  std::vector<SurfaceSearchRound> rounds = {{200, 6, 12}, {800, 10, 4}, {2000, 20, 4}};
  /// Ambiguous when a pose more than 20 deg from the best scores >= this fraction of its score ...
  double max_runner_up_ratio = 0.9;
  /// ... unless one of them sees at least this many times the forehead and nose the others see.
  double evidence_margin = 1.2;
  double noise_sigma_mm = 0.6;  ///< inlier scale of the score (|r| <= 3 sigma) ...
  /// ... or, when set, this at the head's median depth (the caller's noise model).
  std::function<double(double z_mm)> noise_sigma_at;
  /// Starts are placed at up to this many fronts of the capture: the places nearest the camera
  /// once things narrower than a tube are opened away (the face, and a drape over the chest or a
  /// shoulder that may come nearer than it), each start at each.
  size_t anchors = 3;
  /// Each round's score is the inlier fraction times the share of the CT forehead and nose (this
  /// many points of them) that the capture's rays confirm rather than contradict.
  size_t free_space_points = 600;
  int threads = 0;  ///< workers; 0 = std::thread::hardware_concurrency()
  /// When set, read before each hypothesis, for a caller running the search beside other work:
  /// < 0 stops the search (no pose proposed), 0 holds every worker, n > 0 lets the first n run
  /// (the others wait). The result does not depend on it unless it stops the search.
  const std::atomic<int>* gate = nullptr;
  /// When set and built for this target, frame and turns (prepare_surface_search_turns), the
  /// turns' CT side is read from it instead of derived again: the same result, bit for bit. Checked
  /// on every search by its key (the target's own, FineTarget::key, with the frame and the turns):
  /// a cache of another model is derived afresh, not read.
  const SurfaceSearchTurns* turns = nullptr;
};

/// What the search's turns take from the CT model alone, not from the capture: under each turn,
/// which target points face the camera, their centre, and those points in slabs of depth with
/// each slab's bounds. A capture's turn fronts then look at the nearest slabs and at the few
/// slabs that can hold the extreme rays instead of at every facing point (the same fronts, bit
/// for bit; surface_search.cpp says why).
struct SurfaceSearchTurns {
  struct Box {
    Vec3 lo = Vec3::Zero(), hi = Vec3::Zero();  ///< of the slab's turned points
  };
  struct Turn {
    std::vector<uint32_t> facing;  ///< target indices facing the camera, ascending
    /// Positions in `facing`, slab by slab (1 mm of turned depth each, nearest first), in their
    /// order within a slab; slab s is by_slab[slab_start[s] .. slab_start[s + 1]).
    std::vector<uint32_t> by_slab, slab_start;
    std::vector<Box> slab_box;   ///< per slab
    uint32_t median = 0;         ///< position in `facing` of the median depth (select.hpp's median)
    Vec3 centre = Vec3::Zero();  ///< of the facing points, turned
    double reach = 0;            ///< the largest |turned point|, mm
  };
  uint64_t key = 0;         ///< of the target (FineTarget::key), the frame's axes and the turns it was built for
  std::vector<Turn> turns;  ///< yaw-major, as SurfaceSearchOptions lists them
};

/// Built once per CT model (make_ct_model does, for the default turns); `threads` as in
/// SurfaceSearchOptions.
std::shared_ptr<const SurfaceSearchTurns> prepare_surface_search_turns(const FineTarget& target, const FaceFrame& frame,
                                                                       const SurfaceSearchOptions& options = {});

struct SurfaceSearchResult {
  bool ok = false;
  std::string reason;
  Rigid ct_to_camera = Rigid::Identity();
  double yaw_deg = 0, pitch_deg = 0, roll_deg = 0;  ///< where the winner started (not where it ended)
  double score = 0;                                 ///< inlier fraction of the polished fit
  double runner_up_score = 0;                       ///< of the best polished hypothesis more than 20 deg away from the winner
  /// Set when the runner-up was close: of the CT forehead and nose facing the camera, the share
  /// the capture confirms along the camera rays (seen / (seen + contradicted by a measurement
  /// behind it)), under the winner and under the best of the close rivals.
  double evidence = 0, runner_up_evidence = 0;
  int hypotheses = 0;
};

/// Waits while `gate` (SurfaceSearchOptions::gate; none: never) holds worker `worker`; false once
/// it stops the search. For the search's callers to gate their own preparation by, too.
bool wait_for_gate(const std::atomic<int>* gate, int worker = 0);

/// The depth (camera z, mm) of the capture's nearest front: the nearest depth once things narrower
/// than ~35 mm, a tube and its hose, are opened away, unless that is no nearer than 50 mm in front
/// of the nearest thing broad at its own depth. Infinite without points.
double head_front_z(const std::vector<Vec3>& camera_points);

/// The capture's head: the points within `head_depth_mm` of its nearest front (head_front_z).
std::vector<Vec3> head_points(const std::vector<Vec3>& camera_points, double head_depth_mm);

/// `camera_points`: the valid depth points of the capture (occluders removed), camera mm.
/// `frame`: the CT face frame.
SurfaceSearchResult surface_search(const FineTarget& target, const FaceFrame& frame, const std::vector<Vec3>& camera_points,
                                   const SurfaceSearchOptions& options = {});

}  // namespace facereg
