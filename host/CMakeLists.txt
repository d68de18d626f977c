# host: the host side's libraries, below the tools and above the firmware.
add_subdirectory(io)
add_subdirectory(board)
