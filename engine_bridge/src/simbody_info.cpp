// Link check for the Simbody engine bridge -- NOT a feature.
// Verifies that the bridge compiles against the Debian Simbody headers, links
// SimTKsimbody and can build, realize and query a trivial system.
#ifdef NDEBUG
#error "Simbody headers must not be compiled with NDEBUG (Debian libSimTK* are built without it; realizeTopology() crashes)"
#endif

#include "ale/bridge/simbody_info.hpp"

#include <Simbody.h>

#include <sstream>

namespace ale::bridge {
namespace {

struct TinyPendulum {
    SimTK::MultibodySystem system;
    SimTK::SimbodyMatterSubsystem matter{system};
    SimTK::GeneralForceSubsystem forces{system};
    SimTK::State state;

    TinyPendulum() {
        SimTK::Force::UniformGravity gravity(forces, matter, SimTK::Vec3(0, -9.81, 0));
        SimTK::Body::Rigid body(SimTK::MassProperties(1.0, SimTK::Vec3(0), SimTK::UnitInertia(1)));
        SimTK::MobilizedBody::Pin pendulum(matter.Ground(), SimTK::Transform(SimTK::Vec3(0)),
                                           body, SimTK::Transform(SimTK::Vec3(0, 1, 0)));
        state = system.realizeTopology();
        system.realizeModel(state);
        pendulum.setOneQ(state, 0, 0.3);
        system.realize(state, SimTK::Stage::Acceleration);
    }
};

}  // namespace

int SimbodySmokeMobilityCount() {
    TinyPendulum p;
    return p.state.getNU();
}

std::string SimbodyVersionString() {
    TinyPendulum p;
    int major = 0, minor = 0, build = 0;
    SimTK_version_simbody(&major, &minor, &build);
    std::ostringstream os;
    os << "Simbody " << major << '.' << minor << '.' << build
       << "; mobilities=" << p.state.getNU();
    return os.str();
}

}  // namespace ale::bridge
