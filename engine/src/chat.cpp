// chat.cpp - see aff/chat.h (implementation pending)
