// overlay.cpp - see aff/overlay.h (implementation pending)
