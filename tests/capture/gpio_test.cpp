// GPIO: debounce, long press, sim button / flash / LED, and the libgpiod backend's clear failure.
#include <gtest/gtest.h>
#include <poll.h>

#include <filesystem>

#include "headbooth/capture/clock.h"
#include "headbooth/capture/errors.h"
#include "headbooth/capture/gpio.h"
#include "headbooth/capture/sim_gpio.h"

namespace headbooth::capture {
namespace {

using namespace std::chrono_literals;

std::vector<ButtonEventKind> kinds(const std::vector<ButtonEvent>& events) {
    std::vector<ButtonEventKind> k;
    for (const auto& e : events) k.push_back(e.kind);
    return k;
}

TEST(Debouncer, BouncingPressGivesOnePress) {
    Debouncer d({20ms, 2s});
    std::vector<ButtonEvent> all;
    // 5 edges in 10 ms (press, bounce, bounce, bounce, press) — a cheap tactile switch.
    const std::int64_t t = 1'000'000;
    d.edge(true, t);
    d.edge(false, t + 2'000);
    d.edge(true, t + 4'500);
    d.edge(false, t + 7'000);
    d.edge(true, t + 10'000);
    auto early = d.advance(t + 25'000);  // 15 ms after the last edge: not settled yet
    EXPECT_TRUE(early.empty());
    ASSERT_TRUE(d.nextDeadlineUs().has_value());
    EXPECT_EQ(*d.nextDeadlineUs(), t + 30'000);
    for (auto& e : d.advance(t + 30'000)) all.push_back(e);
    // Release, bouncing too.
    d.edge(false, t + 300'000);
    d.edge(true, t + 301'000);
    d.edge(false, t + 303'000);
    for (auto& e : d.advance(t + 400'000)) all.push_back(e);
    EXPECT_EQ(kinds(all), (std::vector<ButtonEventKind>{ButtonEventKind::Down, ButtonEventKind::Up,
                                                        ButtonEventKind::Click}));
    EXPECT_EQ(all[0].timestampUs, t + 10'000);
    EXPECT_EQ(all[2].heldUs, 293'000);
}

TEST(Debouncer, GlitchShorterThanDebounceIsIgnored) {
    Debouncer d({20ms, 2s});
    d.edge(true, 0);
    d.edge(false, 5'000);
    EXPECT_TRUE(d.advance(1'000'000).empty());
    EXPECT_FALSE(d.pressed());
}

TEST(Debouncer, LongPressReportedWhileHeldAndNoClick) {
    Debouncer d({20ms, 2s});
    d.edge(true, 0);
    auto a = d.advance(100'000);
    EXPECT_EQ(kinds(a), (std::vector<ButtonEventKind>{ButtonEventKind::Down}));
    EXPECT_EQ(*d.nextDeadlineUs(), 2'000'000);
    EXPECT_TRUE(d.advance(1'999'000).empty());
    auto b = d.advance(2'000'000);
    ASSERT_EQ(kinds(b), (std::vector<ButtonEventKind>{ButtonEventKind::LongPress}));
    EXPECT_EQ(b[0].heldUs, 2'000'000);
    d.edge(false, 3'000'000);
    auto c = d.advance(3'100'000);
    EXPECT_EQ(kinds(c), (std::vector<ButtonEventKind>{ButtonEventKind::Up}));  // no Click
}

TEST(Debouncer, LongPressFoundEvenWhenPolledOnlyAfterRelease) {
    Debouncer d({20ms, 1s});
    d.edge(true, 0);
    d.edge(false, 1'500'000);
    auto e = d.advance(2'000'000);
    EXPECT_EQ(kinds(e),
              (std::vector<ButtonEventKind>{ButtonEventKind::Down, ButtonEventKind::LongPress,
                                            ButtonEventKind::Up}));
}

TEST(SimGpio, ButtonThroughTheEventFd) {
    GpioOptions o;
    o.backend = "sim";
    o.button = LineSpec{"gpiochip0", 17, "", true};
    o.debounce = {10ms, 1s};
    auto g = openGpio(o);
    ASSERT_TRUE(g.ok()) << g.error().message;
    ASSERT_TRUE(g->button);
    pollfd pfd{g->button->eventFd(), POLLIN, 0};
    EXPECT_EQ(::poll(&pfd, 1, 0), 0);
    const std::int64_t t = monotonicUs();
    for (int i = 0; i < 5; ++i) g->sim->setButton(i % 2 == 0, t + i * 2'000);  // 5 edges, 10 ms
    EXPECT_EQ(::poll(&pfd, 1, 0), 1);
    auto none = g->button->poll(t + 12'000);
    ASSERT_TRUE(none.ok());
    EXPECT_TRUE(none->empty());
    auto down = g->button->poll(t + 20'000);
    ASSERT_TRUE(down.ok());
    EXPECT_EQ(kinds(*down), (std::vector<ButtonEventKind>{ButtonEventKind::Down}));
    g->sim->release(t + 100'000);
    auto up = g->button->poll(t + 200'000);
    EXPECT_EQ(kinds(*up),
              (std::vector<ButtonEventKind>{ButtonEventKind::Up, ButtonEventKind::Click}));

    // wait(): a real-time press is reported once the debounce time has passed.
    g->sim->press();
    auto w = g->button->wait(500ms);
    ASSERT_TRUE(w.ok());
    EXPECT_EQ(kinds(*w), (std::vector<ButtonEventKind>{ButtonEventKind::Down}));
}

TEST(SimGpio, FlashPulseWidthAndPolarity) {
    GpioOptions o;
    o.backend = "sim";
    o.flash = LineSpec{"gpiochip0", 27, "", true};  // active-low driver input
    o.flashWidth = 5ms;
    auto timeline = std::make_shared<FlashTimeline>();
    auto g = openGpio(o, timeline);
    ASSERT_TRUE(g.ok());
    auto p = g->flash->fire();
    ASSERT_TRUE(p.ok());
    EXPECT_GE(p->endUs - p->startUs, 5'000);
    const auto pulses = g->sim->flashPulses();
    ASSERT_EQ(pulses.size(), 1u);
    EXPECT_GE(pulses[0].endUs - pulses[0].startUs, 5'000);
    const auto levels = g->sim->flashLevels();
    ASSERT_EQ(levels.size(), 2u);
    EXPECT_FALSE(levels[0].physical);  // active-low: pulled low while lit
    EXPECT_TRUE(levels[1].physical);
    ASSERT_EQ(timeline->pulses().size(), 1u);
    EXPECT_EQ(timeline->pulses()[0].startUs, p->startUs);
}

TEST(SimGpio, StatusLedOffOnBlink) {
    GpioOptions o;
    o.backend = "sim";
    o.led = LineSpec{"gpiochip0", 22, "", false};
    auto g = openGpio(o);
    ASSERT_TRUE(g.ok());
    ASSERT_TRUE(g->led->set(LedMode::On).ok());
    ASSERT_TRUE(g->led->set(LedMode::Off).ok());
    const std::int64_t t = monotonicUs();
    ASSERT_TRUE(g->led->set(LedMode::Blink, 10ms, 10ms).ok());
    ASSERT_TRUE(g->led->nextDeadlineUs().has_value());
    ASSERT_TRUE(g->led->tick(t + 15'000).ok());  // off phase
    ASSERT_TRUE(g->led->tick(t + 16'000).ok());  // still off: no new write
    ASSERT_TRUE(g->led->tick(t + 25'000).ok());  // on again
    std::vector<bool> levels;
    for (const auto& l : g->sim->ledLevels()) levels.push_back(l.physical);
    EXPECT_EQ(levels, (std::vector<bool>{true, false, true, false, true}));
}

TEST(Libgpiod, NoChipFailsWithAClearMessage) {
    bool anyChip = false;
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator("/dev", ec))
        if (e.path().filename().string().rfind("gpiochip", 0) == 0) anyChip = true;
    if (anyChip) GTEST_SKIP() << "this machine has GPIO chips; not touching real lines";
    GpioOptions o;
    o.backend = "libgpiod";
    o.flash = LineSpec{"gpiochip0", 27, "", false};
    auto g = openGpio(o);
    ASSERT_FALSE(g.ok());
    EXPECT_TRUE((g.error().code == Errc::NoDevice)) << g.error().code;
    EXPECT_NE(g.error().message.find("gpiochip0"), std::string::npos) << g.error().message;
    EXPECT_NE(g.error().message.find("sim"), std::string::npos) << g.error().message;
    o.flash = LineSpec{"", -1, "FLASH", false};
    auto byName = openGpio(o);
    ASSERT_FALSE(byName.ok());
    EXPECT_NE(byName.error().message.find("'FLASH'"), std::string::npos) << byName.error().message;
}

TEST(Libgpiod, RealButtonLine) {
    const char* chip = std::getenv("HEADBOOTH_TEST_GPIO_CHIP");
    if (!chip) GTEST_SKIP() << "set HEADBOOTH_TEST_GPIO_CHIP (and wire a button) to run";
    GpioOptions o;
    o.backend = "libgpiod";
    o.button = LineSpec{chip, 17, "", true};
    auto g = openGpio(o);
    ASSERT_TRUE(g.ok()) << g.error().message;
    EXPECT_GE(g->button->eventFd(), 0);
}

TEST(Gpio, UnknownBackend) {
    GpioOptions o;
    o.backend = "wiringpi";
    auto g = openGpio(o);
    ASSERT_FALSE(g.ok());
    EXPECT_NE(g.error().message.find("wiringpi"), std::string::npos);
}

}  // namespace
}  // namespace headbooth::capture
