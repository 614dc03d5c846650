// prompt.cpp - see aff/prompt.h (implementation pending)
