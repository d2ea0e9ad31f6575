// SPDX-License-Identifier: Apache-2.0
#include "hehpa/io_bridge/links.h"

namespace hehpa::io_bridge {

PlantInbox CanPlantLink::Poll(std::chrono::microseconds timeout) {
  can_.Poll(timeout);
  PlantBusEndpoint::Received r = endpoint_.Take();
  PlantInbox inbox;
  inbox.command = r.command;
  inbox.setpoints = r.setpoints;
  inbox.ticks = std::move(r.ticks);
  inbox.controls = std::move(r.controls);
  inbox.faults = std::move(r.faults);
  return inbox;
}

namespace {

LinkCounters TransportCounters(const TransportStatistics& t) {
  return {{"sent", t.sent},
          {"received", t.received},
          {"dropped_no_buffer", t.dropped_no_buffer},
          {"rx_queue_overflows", t.rx_queue_overflows},
          {"error_frames", t.error_frames},
          {"malformed_reads", t.malformed_reads},
          {"send_failures", t.send_failures}};
}

}  // namespace

LinkCounters CanPlantLink::counters() const {
  LinkCounters out = TransportCounters(can_.statistics());
  out.emplace_back("unsent_frames", endpoint_.unsent_frames());
  out.emplace_back("send_drops", endpoint_.send_drops());
  return out;
}

LinkCounters CanControllerLink::counters() const {
  LinkCounters out = TransportCounters(can_.statistics());
  out.emplace_back("unsent_frames", endpoint_.unsent_frames());
  out.emplace_back("send_drops", endpoint_.send_drops());
  return out;
}

std::vector<ControllerSample> CanControllerLink::Poll(std::chrono::microseconds timeout) {
  can_.Poll(timeout);
  std::vector<ControllerSample> out;
  for (const ControllerBusEndpoint::Sample& s : endpoint_.TakeSamples())
    out.push_back({s.status, s.measurement, s.reference, s.complete});
  return out;
}

std::string PlantLinkGroup::name() const {
  std::string out;
  for (const PlantLink* l : links_) out += (out.empty() ? "" : "+") + l->name();
  return out;
}

PlantInbox PlantLinkGroup::Poll(std::chrono::microseconds timeout) {
  PlantInbox inbox = links_.front()->Poll(timeout);
  // Monitors' commands are ignored, but a test bench may start faults from any of them.
  for (std::size_t i = 1; i < links_.size(); ++i) {
    for (const FaultCommand& f : links_[i]->Poll(std::chrono::microseconds(0)).faults) inbox.faults.push_back(f);
  }
  return inbox;
}

LinkCounters PlantLinkGroup::counters() const {
  LinkCounters out;
  for (const PlantLink* l : links_) {
    for (const auto& [key, value] : l->counters()) out.emplace_back(l->name() + "." + key, value);
  }
  return out;
}

}  // namespace hehpa::io_bridge
