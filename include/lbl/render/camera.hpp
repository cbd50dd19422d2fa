#pragma once
// A pinhole camera: a ray through any point of the image plane.
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "lbl/core/density_field.hpp"
#include "lbl/core/validate.hpp"

namespace lbl::render {

struct Ray {
    Eigen::Vector3d origin;
    Eigen::Vector3d direction;  ///< unit length
};

namespace detail {

inline std::string format_vector(const Eigen::Vector3d& v) {
    std::ostringstream s;
    s << '(' << format_value(v.x()) << ", " << format_value(v.y()) << ", " << format_value(v.z()) << ')';
    return s.str();
}

/// Whether `v` is zero or parallel to the unit vector `direction`: the sine of the angle
/// between them below 1e-9 (relative, so that a long up vector is judged as a short one).
inline bool parallel_or_zero(const Eigen::Vector3d& v, const Eigen::Vector3d& direction) {
    const double norm = v.norm();
    return !(norm > 0) || direction.cross(v).norm() < 1e-9 * norm;
}

}  // namespace detail

inline void require_finite(std::string_view name, const Eigen::Vector3d& v) {
    if (v.allFinite()) return;
    throw std::invalid_argument(std::string(name) + " = " + detail::format_vector(v) + " is not finite");
}

/// The voxel sizes a camera frames: positive and normal, so that a box of sites has a size.
inline constexpr Range voxel_size_range{1e-30, 1e30};

struct Camera {
    /// The field of view a camera may have, degrees: at 0 it sees nothing and the framing camera
    /// stands infinitely far; near 180 a pinhole image is all edge.
    static constexpr Range fov_range{0.01, 179.0};

    Eigen::Vector3d position{0, 0, 0}, target{1, 0, 0}, up{0, 0, 1};
    double fov_y_degrees = 35;  ///< full vertical opening angle
    int width = 640, height = 480;

    void validate() const {
        require_positive("camera width", width);
        require_positive("camera height", height);
        require_in_range("fov_y_degrees", fov_y_degrees, fov_range);
        require_finite("camera position", position);
        require_finite("camera target", target);
        require_finite("camera up", up);
        if (position == target)
            throw std::invalid_argument("camera position and target are the same point " +
                                        detail::format_vector(position) + "; the view direction is undefined");
        const Eigen::Vector3d forward = (target - position).normalized();
        if (detail::parallel_or_zero(up, forward))
            throw std::invalid_argument("camera up " + detail::format_vector(up) +
                                        " is zero or parallel to the view direction " + detail::format_vector(forward));
    }

    /// Ray through image point (px, py): px in [0, width] from the left edge,
    /// py in [0, height] from the top; a pixel's centre is (column + 0.5, row + 0.5).
    [[nodiscard]] Ray ray(double px, double py) const {
        const Eigen::Vector3d forward = (target - position).normalized();
        const Eigen::Vector3d right = forward.cross(up).normalized();
        const Eigen::Vector3d true_up = right.cross(forward);
        const double tan_half = std::tan(fov_y_degrees * std::numbers::pi / 360.0);
        const double aspect = double(width) / double(height);
        const double sx = (2.0 * px / double(width) - 1.0) * tan_half * aspect;
        const double sy = (1.0 - 2.0 * py / double(height)) * tan_half;
        return {position, (forward + sx * right + sy * true_up).normalized()};
    }
};

/// The up vector for a camera looking along `view` when none is asked for: z, or +y for a view
/// along z (straight down or up), so that a top-down camera needs no up of its own. Throws
/// std::invalid_argument for a zero or non-finite view.
inline Eigen::Vector3d default_up(const Eigen::Vector3d& view) {
    require_finite("camera view direction", view);
    if (!(view.norm() > 0)) throw std::invalid_argument("camera view direction is zero");
    const Eigen::Vector3d z_up(0, 0, 1);
    return detail::parallel_or_zero(z_up, view.normalized()) ? Eigen::Vector3d(0, 1, 0) : z_up;
}

/// The box [lo, hi) of the sites of a field denser than 0.05 (a framing camera's); lo > hi where none is.
struct SiteBox {
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
    Eigen::Vector3d hi = Eigen::Vector3d::Constant(-std::numeric_limits<double>::infinity());

    void add(long long x, long long y, long long z) {
        lo = lo.cwiseMin(Eigen::Vector3d(double(x), double(y), double(z)));
        hi = hi.cwiseMax(Eigen::Vector3d(double(x + 1), double(y + 1), double(z + 1)));
    }
    [[nodiscard]] bool empty() const { return (hi.array() < lo.array()).any(); }
    static constexpr float dense = 0.05f;
};

inline SiteBox dense_box(const DensityField<float>& density) {
    const Extents& e = density.extents();
    SiteBox box;
    for (long long z = 0; z < e.nz; ++z)
        for (long long y = 0; y < e.ny; ++y)
            for (long long x = 0; x < e.nx; ++x)
                if (density[e.site(x, y, z)] > SiteBox::dense) box.add(x, y, z);
    return box;
}

/// A camera framing a box of sites of a lattice of extents e, in world units (one site =
/// voxel_size), from the front left and a little below, looking at its centre; the whole
/// lattice's box when the box is empty.
inline Camera framing_camera(SiteBox box, const Extents& e, double voxel_size, int width, int height,
                             double fov_y_degrees = 35.0) {
    // Checked before they are used: a fov of 1e-320 would put the camera at infinity.
    require_positive("camera width", width);
    require_positive("camera height", height);
    require_in_range("fov_y_degrees", fov_y_degrees, Camera::fov_range);
    require_in_range("voxel size", voxel_size, voxel_size_range);
    if (box.empty()) {
        box.lo.setZero();
        box.hi = Eigen::Vector3d(double(e.nx), double(e.ny), double(e.nz));
    }
    const Eigen::Vector3d lo = box.lo * voxel_size, hi = box.hi * voxel_size;
    const Eigen::Vector3d centre = 0.5 * (lo + hi);
    const double radius = 0.5 * (hi - lo).norm();
    const double aspect = std::min(1.0, double(width) / double(height));
    const double distance = 0.9 * radius / std::sin(0.5 * fov_y_degrees * std::numbers::pi / 180.0) / aspect;
    Camera c;
    c.target = centre;
    c.position = centre + distance * Eigen::Vector3d(-0.25, -1.0, -0.3).normalized();
    c.fov_y_degrees = fov_y_degrees;
    c.width = width;
    c.height = height;
    c.validate();
    return c;
}

/// A camera framing the dense part (density > 0.05) of a field (framing_camera of its dense_box).
inline Camera framing_camera(const DensityField<float>& density, double voxel_size, int width, int height,
                             double fov_y_degrees = 35.0) {
    return framing_camera(dense_box(density), density.extents(), voxel_size, width, height, fov_y_degrees);
}

}  // namespace lbl::render
