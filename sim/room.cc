// placeholder translation unit until the room has code
