fn main() {
    std::process::exit(caustics::cli::main());
}
