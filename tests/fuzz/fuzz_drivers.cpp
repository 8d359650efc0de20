// The drivers' decoders on an arbitrary byte stream in arbitrary chunks (the first byte picks the protocol):
// the Dynamixel status parser (and the sync-read words of what it finds), the base board's frame parser (and
// the STATE / HELLO decoders), QTM's packet parser (a size out of bounds is a coop::Error, the documented end
// of a stream) and its 6D decoder. Nothing may crash, read out of bounds or hang.
#include <cstddef>
#include <cstdint>

#include "coop/core/error.hpp"
#include "coop/drivers/base_board.hpp"
#include "coop/drivers/dynamixel.hpp"
#include "coop/drivers/qtm.hpp"

using namespace coop::drivers;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 2) return 0;
  const std::uint8_t which = data[0] % 3, chunk = static_cast<std::uint8_t>(1 + data[1] % 32);
  data += 2;
  size -= 2;
  dynamixel::PacketParser dxl;
  base_board::FrameParser board;
  qtm::PacketParser capture;
  for (std::size_t at = 0; at < size; at += chunk) {
    const std::size_t n = std::min<std::size_t>(chunk, size - at);
    try {
      switch (which) {
        case 0:
          dxl.feed(data + at, n);
          while (const auto p = dxl.next()) dynamixel::sync_read_words(*p, 3, 4, 1);
          break;
        case 1:
          board.feed(data + at, n);
          while (const auto f = board.next()) {
            base_board::decode_state(*f);
            base_board::decode_hello(*f);
          }
          break;
        default:
          capture.feed(data + at, n);
          while (const auto p = capture.next()) qtm::parse_6d(*p);
      }
    } catch (const coop::Error&) {  // QTM: a size out of bounds ends the stream
      return 0;
    }
  }
  return 0;
}
