// The test programs serve "planned" references as the command line and the studio do.
#include <spacearm/planner.hpp>

namespace {
const bool kPlannerServed = (spacearm::registerPlanner(), true);
}  // namespace
