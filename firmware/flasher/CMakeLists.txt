# boomsense flash: Intel HEX, HalfKay protocol, flashing sessions (pure, tested
# against a fake device) and the thin libusb/termios transport.
add_library(boomsense_flasher STATIC src/intel_hex.cpp src/halfkay.cpp src/flash_session.cpp)
target_include_directories(boomsense_flasher PUBLIC include)
target_link_libraries(boomsense_flasher PUBLIC boomsense::protocol PRIVATE boomsense_warnings)
add_library(boomsense::flasher ALIAS boomsense_flasher)

add_library(boomsense_flasher_usb STATIC src/libusb_transport.cpp)
target_link_libraries(boomsense_flasher_usb PUBLIC boomsense_flasher PRIVATE boomsense::protocol PkgConfig::LIBUSB boomsense_warnings)
add_library(boomsense::flasher_usb ALIAS boomsense_flasher_usb)

boomsense_tool_link(boomsense::flasher_usb)
