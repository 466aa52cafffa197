// hrp2_gateway: next views -> walks and head motions of the HRP-2 (see hrp2_gateway_node.hpp).
#include "hrp2_gateway_node.hpp"

#include "vsearch/core/service_main.hpp"

int main(int argc, char** argv) {
  using namespace vsearch;
  return core::service_main<hrp2_gateway::GatewayConfig, hrp2_gateway::GatewayNode>(
      argc, argv, "hrp2_gateway",
      "The HRP-2 gateway: plans the body path (A*) and head motion of each next view within the robot's\n"
      "limits, has the driver (sim_plant) execute it and take the view, reports view reached or why not.");
}
