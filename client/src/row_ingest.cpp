#include "boomsense/client/row_ingest.hpp"

namespace boomsense::client {

RowIngest::RowIngest(size_t server_count) : trackers_(server_count), held_(server_count), stats_(server_count) {}

bool RowIngest::decode_record(const uint8_t* datagram, size_t index, protocol::RecordingRow& row) {
  const protocol::DatagramRecord record = protocol::datagram_record(datagram, index);
  if (protocol::decode_frame(record.frame_bytes, row.frame) != protocol::FrameError::kOk) return false;
  // A stamp the recording cannot hold (e.g. -1 us from a broken server
  // clock) would make the whole file unreadable to the offline tools.
  if (!protocol::recording_time_valid(record.send_time_us)) return false;
  row.send_time_us = record.send_time_us;
  return true;
}

std::vector<StatusBoard::ServerCounts> RowIngest::counts() const {
  std::vector<StatusBoard::ServerCounts> out;
  out.reserve(stats_.size());
  for (size_t i = 0; i < stats_.size(); ++i) {
    StatusBoard::ServerCounts c = stats_[i].counts;
    c.lost = trackers_[i].lost();
    c.duplicates = trackers_[i].duplicates() + trackers_[i].too_old();
    out.push_back(c);
  }
  return out;
}

}  // namespace boomsense::client
