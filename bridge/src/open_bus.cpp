#include "hil/bridge/open_bus.hpp"

#include <stdexcept>

#include "hil/bridge/socket_can_bus.hpp"
#include "hil/bridge/udp_can_bus.hpp"

namespace hil::bridge {

std::unique_ptr<CanBus> open_can_bus(const std::string& spec, int receive_buffer_bytes) {
  if (is_udp_bus_spec(spec)) {
    auto options = parse_udp_bus_spec(spec);
    options.receive_buffer_bytes = receive_buffer_bytes;
    return std::make_unique<UdpMulticastBus>(options);
  }
  SocketCanOptions options;
  options.receive_buffer_bytes = receive_buffer_bytes;
  return std::make_unique<SocketCanBus>(spec, options);
}

bool can_bus_available(const std::string& spec, std::string* reason) {
  try {
    (void)open_can_bus(spec);
    return true;
  } catch (const std::exception& e) {
    if (reason != nullptr) *reason = e.what();
    return false;
  }
}

std::string bus_setup_hint(const std::string& spec) {
  if (is_udp_bus_spec(spec)) {
    return "  the UDP bus needs a multicast route; on a machine with no network (as root):\n"
           "    ip link set lo multicast on; ip route add 224.0.0.0/4 dev lo\n"
           "  or run everything in a private network namespace, where multicast cannot leave the machine:\n"
           "    test/netns_run.sh hil run ... --can udp      (test/netns_run.sh: in this repository)\n";
  }
  return "  create a virtual one (as root):\n    modprobe vcan\n    ip link add dev " + spec +
         " type vcan\n    ip link set up " + spec +
         "\n  or, where the kernel has no CAN (containers, WSL2, CI): --can udp (UDP multicast, python-can's "
         "udp_multicast)\n";
}

std::string describe_bus(const std::string& spec, const CanBus& bus) {
  if (const auto* udp = dynamic_cast<const UdpMulticastBus*>(&bus)) {
    const std::string via =
        udp->outgoing_interface().empty() ? "the routing table's interface" : udp->outgoing_interface();
    return std::string(udp->name()) + " (UDP multicast via " + via + ", ttl " +
           std::to_string(parse_udp_bus_spec(spec).hop_limit) + ")";
  }
  return spec + " (SocketCAN)";
}

runtime::Json to_json(const BusCounters& c) {
  return runtime::Json{{"tx_frames", c.tx_frames},
                       {"rx_frames", c.rx_frames},
                       {"tx_dropped", c.tx_dropped},
                       {"rx_overflow_drops", c.rx_overflow_drops},
                       {"rx_error_frames", c.rx_error_frames},
                       {"rx_ignored", c.rx_ignored},
                       {"rx_malformed", c.rx_malformed},
                       {"interface_down", c.interface_down},
                       {"errors", c.errors}};
}

}  // namespace hil::bridge
